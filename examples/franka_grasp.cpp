// A grasp with the learned visual servo on a Franka Panda, written against libfranka's API.
//
// Three threads, as on the real robot:
//   camera   frames -> detector -> Observation -> AsyncController::submit (the network runs on
//            the AsyncController's own thread, ~25 Hz)
//   robot    libfranka's 1 kHz callback: latest command -> CommandFilter -> base-frame velocity
//   gripper  WidthStreamer -> Gripper::move (which blocks, so it has a thread of its own)
// When the controller converges the arm is at rest and the fingers are at object_width; the
// program then grasps with force.
//
// Here it compiles against examples/franka_stub/ (libfranka is not in Debian), whose "robot" is
// a toy that integrates the command and checks it against the Panda's limits, and the camera is
// a synthetic one (grab_mask below): replace both for a real cell.
//
//   franka_grasp <robot-ip> <model.safetensors> [--seconds S]
//   franka_grasp --random-model [--seconds S]   (a smoke run with an untrained tiny network)
#include <franka/exception.h>
#include <franka/gripper.h>
#include <franka/robot.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <string>
#include <thread>

#include "seegrasp/control/async_controller.hpp"
#include "seegrasp/control/command_filter.hpp"
#include "seegrasp/control/controller.hpp"
#include "seegrasp/control/width_streamer.hpp"
#include "seegrasp/nn/model.hpp"

using namespace seegrasp::control;

namespace {

double seconds_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Stand-in for "camera + detector": a 640x480 mask with the object as a disc that drifts a
// little. On a robot: grab a frame, run your detector or vision::segment_color, return its mask.
cv::Mat grab_mask(double t) {
  cv::Mat mask = cv::Mat::zeros(480, 640, CV_8UC1);
  cv::circle(mask, {320 + static_cast<int>(30 * std::sin(t)), 240}, 70, cv::Scalar(255),
             cv::FILLED);
  return mask;
}

Controller make_controller(const std::string& model, const ControllerConfig& config) {
  if (model != "--random-model") return Controller::load(model, config);
  seegrasp::nn::Model m = seegrasp::nn::Model::random(seegrasp::nn::Architecture::quick(), 1);
  m.label_normalization =
      seegrasp::nn::LabelNormalization{{-0.3, -0.3, -0.3, 0}, {0.3, 0.3, 0.3, 1}};
  m.setup = seegrasp::nn::ModelSetup{.gripper_max_width = 0.08};  // as if trained for the Hand
  return Controller::from_model(std::move(m), config, "random quick model");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: %s <robot-ip> <model.safetensors> [--seconds S]\n"
                 "       %s --random-model [--seconds S]\n",
                 argv[0], argv[0]);
    return 2;
  }
  const bool smoke = std::strcmp(argv[1], "--random-model") == 0;
  const std::string robot_ip = smoke ? "stub" : argv[1];
  const std::string model = smoke ? "--random-model" : (argc > 2 ? argv[2] : "");
  double max_seconds = 30.0;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--seconds") == 0) max_seconds = std::atof(argv[i + 1]);
  }

  try {
    // --- the ~20 lines an integrator writes (docs/integration.md) ---
    ControllerConfig config;
    config.object_width = 0.07;  // m: an apple, measured across where the fingers close
    AsyncController async(make_controller(model, config));
    CommandFilter filter(async.config());  // max_width: the opening the model was trained for
    franka::Robot robot(robot_ip);
    franka::Gripper gripper(robot_ip);
    // Hand-eye calibration: the camera frame's rotation in the end-effector frame, and where the
    // camera sits in it (only needed once the model turns the hand: docs/integration.md).
    const Eigen::Matrix3d EE_R_camera = Eigen::Matrix3d::Identity();
    const Eigen::Vector3d EE_p_camera(0.0, 0.0, -0.095);

    std::atomic<bool> running{true};
    std::atomic<double> wanted_width{*async.config().max_width};
    std::thread camera([&] {
      const double t0 = seconds_now();
      while (running) {
        const double t = seconds_now();
        async.submit(Observation::from_mask(grab_mask(t - t0)), t);
        std::this_thread::sleep_for(std::chrono::milliseconds(40));  // a 25 Hz camera
      }
    });
    std::thread fingers([&] {
      WidthStreamer streamer;
      while (running) {
        if (auto w = streamer.update(wanted_width.load(), seconds_now())) {
          gripper.move(*w, config.max_width_speed);  // blocks until the fingers stop
        } else {
          std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
      }
    });

    double elapsed = 0.0;
    Status final_status = Status::NoTarget;
    robot.control([&](const franka::RobotState& state,
                      franka::Duration period) -> franka::CartesianVelocities {
      elapsed += period.toSec();
      const Eigen::Map<const Eigen::Matrix4d> O_T_EE(state.O_T_EE.data());
      const Eigen::Matrix3d base_R_camera = O_T_EE.topLeftCorner<3, 3>() * EE_R_camera;
      // Past the time limit, hand the filter a stop: any status but Approaching makes it brake.
      const bool give_up = elapsed > max_seconds;
      Command latest = async.latest();
      if (give_up) latest.status = Status::Fault;
      const FilteredCommand out = filter.update(latest, base_R_camera, period.toSec());
      wanted_width.store(out.gripper_width);
      if (!give_up) final_status = out.status;
      // The filter's velocities are the camera's; libfranka wants the end effector's twist. The
      // angular velocity is the same for the whole hand; the linear one gains w x (EE - camera).
      const Eigen::Vector3d& w = out.base_angular_velocity;
      const Eigen::Vector3d O_from_camera_to_EE = -(O_T_EE.topLeftCorner<3, 3>() * EE_p_camera);
      const Eigen::Vector3d v_EE = out.base_linear_velocity + w.cross(O_from_camera_to_EE);
      const franka::CartesianVelocities v{{v_EE.x(), v_EE.y(), v_EE.z(), w.x(), w.y(), w.z()}};
      // End the motion once converged (or stopped) and at rest.
      if ((out.status == Status::Converged || give_up) && out.at_rest) {
        if (!give_up) final_status = Status::Converged;
        return franka::MotionFinished(v);
      }
      return v;
    });
    // --- end of the integrator's lines ---

    running = false;
    camera.join();
    fingers.join();
    if (final_status == Status::Converged) {
      const bool held = gripper.grasp(config.object_width, config.max_width_speed, 20.0);
      std::printf("converged; grasp %s\n", held ? "holds" : "missed");
    } else {
      std::printf(
          "stopped after %.1f s without converging (status %s); %llu ticks, %llu frames "
          "dropped, slowest tick %.1f ms\n",
          elapsed, to_string(final_status), static_cast<unsigned long long>(async.ticks()),
          static_cast<unsigned long long>(async.dropped()), async.max_tick_s() * 1e3);
    }
    return 0;
  } catch (const franka::Exception& e) {
    std::fprintf(stderr, "robot: %s\n", e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
  }
  return 1;
}
