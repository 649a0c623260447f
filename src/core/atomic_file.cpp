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

}  // namespace

fs::path temporary_path_for(const fs::path& final_path) {
  fs::path tmp = final_path;
  tmp += ".tmp-" + std::to_string(::getpid());
  return tmp;
}

void commit_file(const fs::path& temporary, const fs::path& final_path) {
  fsync_path(temporary, false);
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
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) throw FileError(path.string() + ": cannot read: " + ec.message());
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
