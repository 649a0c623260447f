// Written against docs/api.md only, as C++17 (the standard of ROS 2 Humble and libfranka): the
// control loop an integrator writes, on the model file api_cpp20 saved (argv[1]). A camera thread
// submits detections at 25 Hz to an AsyncController; a 1 kHz loop filters the newest command into
// the base frame; a WidthStreamer decides the gripper moves. Checks the documented limits.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "seegrasp/control/async_controller.hpp"
#include "seegrasp/control/command_filter.hpp"
#include "seegrasp/control/width_streamer.hpp"
#include "seegrasp/core/error.hpp"

int main(int argc, char** argv) {
  using namespace seegrasp::control;
  if (argc != 2) {
    std::fprintf(stderr, "usage: api_cpp17 MODEL.safetensors\n");
    return 2;
  }
  try {
    ControllerConfig config;
    config.object_width = 0.05;
    config.inference_threads = 1;  // 0 would take every core
    AsyncController async(Controller::load(std::filesystem::path(argv[1]), config));
    if (!async.config().max_width) return 1;  // resolved from the model
    CommandFilter filter(async.config());
    WidthStreamer streamer;

    std::thread camera([&] {
      for (int frame = 0; frame < 25; ++frame) {
        async.submit(Observation::from_circle({320.0, 240.0 + frame}, 40.0, {640, 480}),
                     frame * 0.04);
        std::this_thread::sleep_for(std::chrono::milliseconds(40));
      }
    });
    const Eigen::Matrix3d base_R_camera = Eigen::Matrix3d::Identity();
    double fastest = 0.0;
    int moves = 0;
    for (int step = 0; step < 1000; ++step) {  // 1 s at 1 kHz
      const FilteredCommand out = filter.update(async.latest(), base_R_camera, 1e-3);
      fastest = std::max(fastest, out.base_linear_velocity.norm());
      if (streamer.update(out.gripper_width, step * 1e-3)) ++moves;
      std::this_thread::sleep_for(std::chrono::microseconds(1000));
    }
    camera.join();
    async.stop();
    if (!(fastest <= config.max_speed * (1 + 1e-9))) {
      std::printf("api17 speed limit broken: %g m/s\n", fastest);
      return 1;
    }
    std::printf("api17 ok: %llu ticks, %llu frames dropped, fastest %.4f m/s, %d gripper moves, "
                "last tick %.1f ms\n",
                static_cast<unsigned long long>(async.ticks()),
                static_cast<unsigned long long>(async.dropped()), fastest, moves,
                async.last_tick_s() * 1e3);
  } catch (const seegrasp::Error& e) {
    std::fprintf(stderr, "api17: %s\n", e.what());
    return 1;
  }
  return 0;
}
