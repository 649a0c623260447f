#pragma once
// Each subcommand lives in its own file and registers itself here, so adding a command never
// touches main.cpp:
//
//   static void add_predict(CLI::App& app) { auto* cmd = app.add_subcommand("predict", "..."); ... }
//   SEEGRASP_COMMAND(add_predict)
//
// A command's callback throws on failure; main() prints the message and exits with status 1.
// Usage errors (unknown option, bad value) exit with CLI11's status (non-zero).
#include <CLI/CLI.hpp>
#include <functional>
#include <vector>

namespace seegrasp::cli {

using CommandAdder = void (*)(CLI::App&);

std::vector<CommandAdder>& command_registry();

struct CommandRegistration {
  explicit CommandRegistration(CommandAdder adder) { command_registry().push_back(adder); }
};

}  // namespace seegrasp::cli

#define SEEGRASP_COMMAND_CONCAT2(a, b) a##b
#define SEEGRASP_COMMAND_CONCAT(a, b) SEEGRASP_COMMAND_CONCAT2(a, b)
#define SEEGRASP_COMMAND(adder)                                                             \
  static const ::seegrasp::cli::CommandRegistration SEEGRASP_COMMAND_CONCAT(registration_, \
                                                                            __LINE__)(adder);
