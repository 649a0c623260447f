// Uses one public entry point of each linked module, so a missing symbol or header fails the
// build. Compiled as C++17: every header of seegrasp::control, and what they include, must be.
// (seegrasp::nn's own headers are C++20: nn_main.cpp.)
#include <cstdio>
#include <string>

#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/core/warning.hpp"
#ifdef SEEGRASP_CONSUMER_CONTROL
#include "seegrasp/control/async_controller.hpp"
#include "seegrasp/control/command.hpp"
#include "seegrasp/control/command_filter.hpp"
#include "seegrasp/control/controller.hpp"
#include "seegrasp/control/controller_config.hpp"
#include "seegrasp/control/latest_value.hpp"
#include "seegrasp/control/motion_limiter.hpp"
#include "seegrasp/control/observation.hpp"
#include "seegrasp/control/policy.hpp"
#include "seegrasp/control/width_streamer.hpp"
#endif

int main() {
  std::printf("standard %ld\n", static_cast<long>(__cplusplus));
  seegrasp::Rng rng(1);
  std::printf("rng %llu\n", static_cast<unsigned long long>(rng.next_u64() % 1000));
#ifdef SEEGRASP_CONSUMER_CONTROL
  using namespace seegrasp::control;
  ControllerConfig config;  // C++17: no designated initialisers
  config.object_width = 0.07;
  config.validate();
  std::printf("control max_speed %g\n", config.max_speed);
  // What an integrator's code touches, besides a model file: the 1 kHz filter, an observation.
  config.max_width = 0.08;
  CommandFilter filter(config);
  const FilteredCommand out = filter.update(Command{}, Eigen::Matrix3d::Identity(), 1e-3);
  const Observation seen = Observation::from_circle({320.0f, 240.0f}, 60.0f, {640, 480});
  std::printf("filter %s, observation %d\n", to_string(out.status), static_cast<int>(seen.kind()));
  try {
    Controller::load("no-such-model.safetensors", config);
  } catch (const seegrasp::FileError& e) {
    std::printf("load refused: %s\n", e.what());
  }
#endif
  return 0;
}
