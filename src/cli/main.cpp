// build/seegrasp: one binary, one subcommand per job, listed here in the order --help shows them:
// the whole pipeline first, then its steps, then the tools.
#include <cstdio>
#include <exception>

#include "command.hpp"

int main(int argc, char** argv) {
  namespace cli = seegrasp::cli;
  CLI::App app{
      "seegrasp: learned image-based visual servoing with arm-gripper synergy.\n"
      "One network maps (current image, target image) to [vx, vy, vz, gripper width]."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "seegrasp " SEEGRASP_VERSION);
#if defined(SEEGRASP_HAVE_REPORT)
  cli::add_demo_command(app);
#endif
#if defined(SEEGRASP_HAVE_EXPERT)
  cli::add_generate_command(app);
#endif
#if defined(SEEGRASP_HAVE_TRAIN)
  cli::add_train_command(app);
#endif
#if defined(SEEGRASP_HAVE_DAGGER)
  cli::add_dagger_command(app);
#endif
#if defined(SEEGRASP_HAVE_REPORT)
  cli::add_eval_command(app);
#endif
#if defined(SEEGRASP_HAVE_SERVO)
  cli::add_servo_command(app);
#endif
#if defined(SEEGRASP_HAVE_NN)
  cli::add_predict_command(app);
#endif
#if defined(SEEGRASP_HAVE_SIM)
  cli::add_render_command(app);
#endif
  cli::add_inspect_command(app);
  cli::add_bench_command(app);
  // Exit status: 0 done (and --help, --version), 2 the command line is wrong (CLI11's own codes,
  // 105 and the like, say nothing to a script), 1 the work failed (a file refused, a run stopped).
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "seegrasp: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
