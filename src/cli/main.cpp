// build/seegrasp: one binary, one subcommand per job (commands.cpp lists them in --help's order).
#include <csignal>
#include <cstdio>
#include <exception>

#include "command.hpp"
#include "stop_request.hpp"

int main(int argc, char** argv) {
  namespace cli = seegrasp::cli;
  CLI::App app{
      "seegrasp: learned image-based visual servoing with arm-gripper synergy.\n"
      "One network maps (current image, target image) to [vx, vy, vz, gripper width]."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "seegrasp " SEEGRASP_VERSION);
  cli::add_commands(app);
  // Exit status: 0 done (and --help, --version), 2 the command line is wrong (CLI11's own codes,
  // 105 and the like, say nothing to a script), 1 the work failed (a file refused, a run stopped).
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const cli::Interrupted& e) {
    // Die of the signal, as the shell expects (exit status 128 + signal).
    std::signal(e.signal(), SIG_DFL);
    std::raise(e.signal());
    return 128 + e.signal();  // not reached
  } catch (const std::exception& e) {
    std::fprintf(stderr, "seegrasp: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
