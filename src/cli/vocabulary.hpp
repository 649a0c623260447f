#pragma once
// One command-line vocabulary for every subcommand (docs/cli.md, "Conventions"):
//   --out DIR            a run folder (train, dagger, demo, render): created, holds the outputs
//   --dataset FILE       the dataset: read by train, dagger, bench; written by generate
//   --model FILE         a model file to read
//   --json FILE          also write a JSON report to FILE (atomically); "-" prints it instead
//   --image / --video    inputs (a photo, a video file); --camera-device N a V4L2 camera
//   --episode-video, --annotated, --plots, --camera-frames   other outputs, named by what they hold
//   --feed-forward on|off, speeds in m/s, durations in s, angles in deg
// Help texts end with "(default X)", the default read from the configuration struct the option
// fills, never written twice. A spelling retired in version 1 is refused with the new one named.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::cli {

// --json FILE: the report written atomically, or printed on standard output for "-".
inline void write_json_output(const std::filesystem::path& path, const std::string& text) {
  if (path == "-") {
    std::fwrite(text.data(), 1, text.size(), stdout);
    return;
  }
  write_file_atomically(path, text);
  std::printf("json: %s\n", path.c_str());
}

// "(default 0.03)" for a value, as help texts end.
template <typename T>
std::string default_text(const T& value) {
  std::ostringstream out;
  out << "(default " << value << ")";
  return out.str();
}

// Options retired in version 1: given anyway, they stop the command with a message that names
// the spelling to use instead. Hidden from --help.
class RetiredOptions {
 public:
  explicit RetiredOptions(CLI::App* cmd) : cmd_(cmd) {}

  void add(const std::string& old_name, const std::string& instead) {
    auto value = std::make_shared<std::string>();
    CLI::Option* option = cmd_->add_option(old_name, *value)->expected(0, 1)->group("");
    retired_.push_back({option, old_name, instead, value});
  }

  // Throws a usage error (exit status 2) for the first retired option given. Call first in the
  // callback.
  void refuse_given() const {
    for (const Retired& r : retired_) {
      if (r.option->count() > 0) refuse(cmd_->get_name() + " " + r.old_name +
                                        " was renamed in seegrasp 1.0: " + r.instead);
    }
  }

  // A command line that no longer means what it did: a usage error, as CLI11's own are.
  [[noreturn]] static void refuse(const std::string& message) {
    throw CLI::ValidationError(message);
  }

 private:
  struct Retired {
    CLI::Option* option;
    std::string old_name;
    std::string instead;
    std::shared_ptr<std::string> value;  // CLI11 needs somewhere to put it
  };
  CLI::App* cmd_;
  std::vector<Retired> retired_;
};

// --feed-forward [on|off] into `value`: given alone it means on; not given, `value` keeps its
// default.
inline CLI::Option* add_on_off(CLI::App* cmd, const std::string& name, bool& value,
                               const std::string& help) {
  auto text = std::make_shared<std::string>(value ? "on" : "off");
  return cmd->add_option(name, *text, help)
      ->expected(0, 1)
      ->default_str("on")  // what a bare --name means
      ->option_text("[on|off]")
      ->check(CLI::IsMember({"on", "off"}))
      ->each([&value, text](const std::string& v) { value = v == "on"; });
}

}  // namespace seegrasp::cli
