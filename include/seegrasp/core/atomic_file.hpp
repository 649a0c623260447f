#pragma once
// Crash-safe file output: write to a temporary file beside the destination, flush it to disk,
// then rename it over the final name. A reader therefore sees either the old file or the complete
// new one, never a half-written file under the final name, even after kill -9 or a power cut.
#include <filesystem>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

namespace seegrasp {

// The temporary name used for `final_path` by this process: "<final>.tmp-<pid>".
std::filesystem::path temporary_path_for(const std::filesystem::path& final_path);

// Writes `bytes` to `path` atomically. Throws FileError naming the path (unwritable folder,
// full disk, failed rename); on failure the temporary is removed and any old file stays.
void write_file_atomically(const std::filesystem::path& path, std::string_view bytes);

// Moves a finished temporary file onto its final name: fsync(file), rename, fsync(folder).
// Throws FileError naming both paths.
void commit_file(const std::filesystem::path& temporary, const std::filesystem::path& final_path);

// Writes the whole file with `write` (which receives the temporary path and must create and close
// it), then commits it. Used for formats written by other libraries (HDF5, PNG, MP4).
void write_file_atomically_with(const std::filesystem::path& path,
                                const std::function<void(const std::filesystem::path&)>& write);

// The size of the regular file `path` (a symbolic link to one counts). Throws FileError naming
// the path if it does not exist or is something else (a FIFO, a device, a directory, a socket):
// opening one of those could block forever or read without end, so every loader asks first.
std::uintmax_t regular_file_size(const std::filesystem::path& path);

// Throws FileError naming the path if something that a written file must not replace sits there
// (a directory, a device, a FIFO, a socket); a regular file, a symbolic link or nothing is fine.
// write_file_atomically*, commit_file and every writer of ours check it before writing.
void check_replaceable(const std::filesystem::path& path);

// For outputs named on a command line, checked before any work: the folder of `file` exists and
// is writable, and nothing that must not be replaced sits at `file` (check_replaceable). Throws
// FileError "<file>: <what> folder F does not exist" and the like; `what` names the option.
void check_output_path(const std::filesystem::path& file, std::string_view what);

// Reads a whole file. Throws FileError naming the path if it is not a regular file, cannot be
// opened or read, or if it is larger than `max_bytes` (checked before anything is allocated).
std::string read_file(const std::filesystem::path& path, std::uintmax_t max_bytes);

}  // namespace seegrasp
