// build/seegrasp: one binary, one subcommand per job (generate, train, eval, demo, bench, ...).
#include <cstdio>
#include <exception>

#include "command.hpp"

namespace seegrasp::cli {
std::vector<CommandAdder>& command_registry() {
  static std::vector<CommandAdder> registry;
  return registry;
}
}  // namespace seegrasp::cli

int main(int argc, char** argv) {
  CLI::App app{
      "seegrasp: learned image-based visual servoing with arm-gripper synergy.\n"
      "One network maps (current image, target image) to [vx, vy, vz, gripper width]."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "seegrasp " SEEGRASP_VERSION);
  for (const auto add : seegrasp::cli::command_registry()) add(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "seegrasp: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
