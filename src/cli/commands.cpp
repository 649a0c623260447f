// The subcommands in the order --help shows them: the whole pipeline first, then its steps, then
// the tools. Shared by build/seegrasp (main.cpp) and the Python package, which runs the same
// commands in its own process.
#include "command.hpp"

namespace seegrasp::cli {

void add_commands(CLI::App& app) {
#if defined(SEEGRASP_HAVE_REPORT)
  add_demo_command(app);
#endif
#if defined(SEEGRASP_HAVE_EXPERT)
  add_generate_command(app);
#endif
#if defined(SEEGRASP_HAVE_TRAIN)
  add_train_command(app);
#endif
#if defined(SEEGRASP_HAVE_DAGGER)
  add_dagger_command(app);
#endif
#if defined(SEEGRASP_HAVE_REPORT)
  add_eval_command(app);
#endif
#if defined(SEEGRASP_HAVE_SERVO)
  add_servo_command(app);
#endif
#if defined(SEEGRASP_HAVE_NN)
  add_predict_command(app);
#endif
#if defined(SEEGRASP_HAVE_ONNX_EXPORT)
  add_export_command(app);
#endif
#if defined(SEEGRASP_HAVE_SIM)
  add_render_command(app);
#endif
  add_inspect_command(app);
  add_bench_command(app);
}

}  // namespace seegrasp::cli
