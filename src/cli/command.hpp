#pragma once
// The subcommands of build/seegrasp. Each lives in its own file (src/cli/<name>.cpp) and adds
// itself to the app with add_<name>_command; add_commands() (commands.cpp) calls them in one
// ordered list, which is the order `seegrasp --help` shows. A command whose module is not built is left out of that list
// (src/cli/CMakeLists.txt compiles its file only with the module).
//
//   void add_predict_command(CLI::App& app) {
//     auto* cmd = app.add_subcommand("predict", "...");
//     ...
//     cmd->callback([=] { ... });
//   }
//
// A command's callback throws on failure; main() prints the message and exits with status 1.
// Usage errors (unknown option, bad value) exit with CLI11's status (non-zero).
//
// The commands are a static library (seegrasp_cli_commands) that main.cpp and the Python package
// (src/python, which runs them in its own process) link.
#include <CLI/CLI.hpp>

namespace seegrasp::cli {

// Every command of this build, in --help's order (commands.cpp).
void add_commands(CLI::App& app);

void add_demo_command(CLI::App& app);      // demo.cpp (report and train)
void add_generate_command(CLI::App& app);  // generate.cpp (expert)
void add_train_command(CLI::App& app);     // train.cpp (train)
void add_dagger_command(CLI::App& app);    // dagger.cpp (dagger)
void add_eval_command(CLI::App& app);      // eval.cpp (report)
void add_servo_command(CLI::App& app);     // servo.cpp (servo)
void add_predict_command(CLI::App& app);   // predict.cpp (nn)
void add_export_command(CLI::App& app);    // export.cpp (onnx_export)
void add_render_command(CLI::App& app);    // render.cpp (sim)
void add_inspect_command(CLI::App& app);   // inspect.cpp (always)
void add_bench_command(CLI::App& app);     // bench.cpp (always)

}  // namespace seegrasp::cli
