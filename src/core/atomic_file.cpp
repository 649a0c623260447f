#include "seegrasp/core/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "seegrasp/core/error.hpp"

namespace seegrasp {
namespace fs = std::filesystem;

namespace {

std::string errno_text() { return std::strerror(errno); }

void fsync_path(const fs::path& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) {
    // A folder that cannot be opened for fsync (some filesystems) is not worth failing over.
    if (directory) return;
    throw FileError(path.string() + ": cannot open for fsync: " + errno_text());
  }
  const int rc = ::fsync(fd);
  const std::string why = errno_text();
  ::close(fd);
  if (rc != 0 && !directory) throw FileError(path.string() + ": fsync failed: " + why);
}

// "a FIFO", "a directory", ... for messages.
const char* kind_of(fs::file_type type) {
  switch (type) {
    case fs::file_type::directory: return "a directory";
    case fs::file_type::fifo: return "a FIFO";
    case fs::file_type::character: return "a character device";
    case fs::file_type::block: return "a block device";
    case fs::file_type::socket: return "a socket";
    default: return "not a regular file";
  }
}

}  // namespace

std::uintmax_t regular_file_size(const fs::path& path) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || !fs::exists(status)) {
    throw FileError(path.string() + ": cannot read: " +
                    (ec ? ec.message() : std::string("No such file or directory")));
  }
  if (!fs::is_regular_file(status)) {
    throw FileError(path.string() + ": is " + kind_of(status.type()) +
                    ", not a regular file: refused (only regular files are read)");
  }
  const auto size = fs::file_size(path, ec);
  if (ec) throw FileError(path.string() + ": cannot read: " + ec.message());
  return size;
}

void check_replaceable(const fs::path& path) {
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(path, ec);
  if (ec || !fs::exists(status)) return;  // nothing there (or unreadable: the write will say)
  if (fs::is_regular_file(status) || fs::is_symlink(status)) return;
  throw FileError(path.string() + ": is " + kind_of(status.type()) +
                  ": refusing to replace it with a file (give the path of a file to write)");
}

void check_output_path(const fs::path& file, std::string_view what) {
  const fs::path folder = file.parent_path().empty() ? fs::path(".") : file.parent_path();
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    throw FileError(file.string() + ": " + std::string(what) + " folder " + folder.string() +
                    " does not exist");
  }
  if (::access(folder.c_str(), W_OK) != 0) {
    throw FileError(file.string() + ": " + std::string(what) + " folder " + folder.string() +
                    " is not writable");
  }
  check_replaceable(file);
}

fs::path temporary_path_for(const fs::path& final_path) {
  fs::path tmp = final_path;
  tmp += ".tmp-" + std::to_string(::getpid());
  return tmp;
}

void commit_file(const fs::path& temporary, const fs::path& final_path) {
  fsync_path(temporary, false);
  try {
    check_replaceable(final_path);  // it may have appeared while the temporary was written
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
  std::error_code ec;
  fs::rename(temporary, final_path, ec);
  if (ec) {
    fs::remove(temporary, ec);
    throw FileError(final_path.string() + ": cannot rename " + temporary.string() +
                    " onto it: " + ec.message());
  }
  const fs::path folder = final_path.has_parent_path() ? final_path.parent_path() : fs::path(".");
  fsync_path(folder, true);
}

void write_file_atomically(const fs::path& path, std::string_view bytes) {
  write_file_atomically_with(path, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw FileError(path.string() + ": cannot create " + tmp.string() + ": " + errno_text());
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) throw FileError(path.string() + ": write failed (disk full?): " + errno_text());
  });
}

void write_file_atomically_with(const fs::path& path,
                                const std::function<void(const fs::path&)>& write) {
  check_replaceable(path);
  const fs::path tmp = temporary_path_for(path);
  try {
    write(tmp);
    commit_file(tmp, path);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

std::string read_file(const fs::path& path, std::uintmax_t max_bytes) {
  const auto size = regular_file_size(path);
  if (size > max_bytes) {
    throw FileError(path.string() + ": file is " + std::to_string(size) +
                    " bytes, more than the limit of " + std::to_string(max_bytes));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path.string() + ": cannot open: " + errno_text());
  std::string bytes(static_cast<std::size_t>(size), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(size));
  if (in.gcount() != static_cast<std::streamsize>(size)) {
    throw FileError(path.string() + ": short read (file changed while reading?)");
  }
  return bytes;
}

}  // namespace seegrasp
