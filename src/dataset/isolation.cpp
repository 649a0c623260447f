#include "isolation.hpp"

#include <dlfcn.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <system_error>

#include "seegrasp/core/error.hpp"
#include "seegrasp/core/helper_process.hpp"

namespace seegrasp::dataset::detail {
namespace fs = std::filesystem;

namespace {

constexpr const char* kCheckerName = "seegrasp-dataset-check";
// Set by the build (src/dataset/CMakeLists.txt): from the installed library's folder to the
// installed checker's. In the build tree the checker sits at <build>/libexec/seegrasp/ beside
// <build>/lib/, as an installed static program in bin/ finds it at ../libexec/seegrasp/.
#ifndef SEEGRASP_CHECKER_FROM_LIBDIR
#define SEEGRASP_CHECKER_FROM_LIBDIR "../libexec/seegrasp"
#endif

// The file that holds this code: the shared library, or the program itself when linked
// statically (dladdr then names the program as it was started, so /proc/self/exe is asked).
fs::path this_binary() {
  static const char anchor = 0;
  Dl_info info{};
  if (::dladdr(&anchor, &info) != 0 && info.dli_fname != nullptr && info.dli_fname[0] == '/') {
    return fs::path(info.dli_fname);
  }
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : self;
}

bool is_program(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0;
}

void close_quietly(int fd) {
  if (fd >= 0) ::close(fd);
}

// The file image for the checker's standard input, in an anonymous file of its own.
int file_image_descriptor(std::string_view bytes, const std::string& name) {
  const int fd = ::memfd_create("seegrasp-dataset-image", MFD_CLOEXEC);
  if (fd < 0) {
    throw FileError(name + ": cannot hand the file image to the checker: memfd_create: " +
                    std::strerror(errno));
  }
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int e = errno;
      ::close(fd);
      throw FileError(name + ": cannot hand the file image to the checker: write: " +
                      std::strerror(e));
    }
    done += static_cast<std::size_t>(n);
  }
  ::lseek(fd, 0, SEEK_SET);
  return fd;
}

template <typename T>
T parse_number(std::string_view key, std::string_view text) {
  T value{};
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size()) {
    throw ConfigError(std::string(kCheckerName) + ": --" + std::string(key) + "=" +
                      std::string(text) + ": expected a whole number");
  }
  return value;
}

}  // namespace

fs::path find_checker(const ReaderOptions& options, std::string_view file) {
  if (!options.checker.empty()) return options.checker;
  if (const char* env = std::getenv("SEEGRASP_DATASET_CHECKER"); env != nullptr && *env != 0) {
    return fs::path(env);
  }
  const fs::path folder = this_binary().parent_path();
  std::vector<fs::path> tried;
  for (const char* relative : {SEEGRASP_CHECKER_FROM_LIBDIR, "../libexec/seegrasp"}) {
    const fs::path candidate = (folder / relative / kCheckerName).lexically_normal();
    if (is_program(candidate)) return candidate;
    tried.push_back(candidate);
  }
  std::string places;
  for (const fs::path& p : tried) places += (places.empty() ? "" : ", ") + p.string();
  throw FileError(std::string(file) + ": cannot check it in a separate process: the checker " +
                  kCheckerName + " is not installed (looked for " + places +
                  "); set SEEGRASP_DATASET_CHECKER or ReaderOptions::checker to its path, or " +
                  "ReaderOptions::isolate = false for files you trust");
}

std::vector<std::string> checker_arguments(const std::string& name, const ReaderOptions& o,
                                           const fs::path* path) {
  std::vector<std::string> args{
      "--name=" + name,
      "--open-datasets=" + std::to_string(o.open_datasets),
      "--max-image-side=" + std::to_string(o.max_image_side),
      "--max-samples-per-demo=" + std::to_string(o.max_samples_per_demo),
      "--max-demos=" + std::to_string(o.max_demos),
      "--max-chunk-bytes=" + std::to_string(o.max_chunk_bytes),
      "--max-attribute-bytes=" + std::to_string(o.max_attribute_bytes),
  };
  args.push_back(path != nullptr ? "--path=" + path->string() : "--stdin");
  return args;
}

CheckRequest parse_checker_arguments(const std::vector<std::string>& args) {
  CheckRequest r;
  bool source = false;
  for (const std::string& arg : args) {
    if (arg == "--stdin") {
      source = true;
      continue;
    }
    const std::size_t eq = arg.find('=');
    if (arg.rfind("--", 0) != 0 || eq == std::string::npos) {
      throw ConfigError(std::string(kCheckerName) + ": unexpected argument \"" + arg +
                        "\" (this program is started by the dataset reader, not by hand)");
    }
    const std::string key = arg.substr(2, eq - 2);
    const std::string value = arg.substr(eq + 1);
    if (key == "name") {
      r.name = value;
    } else if (key == "path") {
      r.path = value;
      source = true;
    } else if (key == "open-datasets") {
      r.options.open_datasets = parse_number<int>(key, value);
    } else if (key == "max-image-side") {
      r.options.max_image_side = parse_number<int>(key, value);
    } else if (key == "max-samples-per-demo") {
      r.options.max_samples_per_demo = parse_number<std::uint64_t>(key, value);
    } else if (key == "max-demos") {
      r.options.max_demos = parse_number<std::uint64_t>(key, value);
    } else if (key == "max-chunk-bytes") {
      r.options.max_chunk_bytes = parse_number<std::size_t>(key, value);
    } else if (key == "max-attribute-bytes") {
      r.options.max_attribute_bytes = parse_number<std::size_t>(key, value);
    } else {
      throw ConfigError(std::string(kCheckerName) + ": unknown option --" + key);
    }
  }
  if (!source) throw ConfigError(std::string(kCheckerName) + ": expected --path=FILE or --stdin");
  r.options.isolate = false;  // it is the isolation
  return r;
}

void check_in_helper(const std::string& name, const ReaderOptions& options, const fs::path* path,
                     std::string_view bytes) {
  const fs::path program = find_checker(options, name);
  HelperProcessOptions helper{.timeout_s = options.isolation_timeout_s};
  if (path == nullptr) helper.stdin_fd = file_image_descriptor(bytes, name);
  try {
    run_helper(program, checker_arguments(name, options, path), name, helper);
  } catch (...) {
    close_quietly(helper.stdin_fd);
    throw;
  }
  close_quietly(helper.stdin_fd);
}

void read_everything_libhdf5_reads(const Reader& reader) {
  // The constructor has read every demo's states already.
  std::vector<std::uint8_t> target(reader.image_format().bytes());
  for (const DemoInfo& d : reader.demos()) reader.read_target_image(d.demo, target);
}

}  // namespace seegrasp::dataset::detail
