// A grasp on the simulated Panda, driven through the public controller API exactly as a real arm
// is driven (docs/integration.md), with the simulator in the robot's place:
//
//   camera    every 40 ms: render the ball mask -> Observation::from_mask -> AsyncController::
//             submit (the network runs on the AsyncController's own thread)
//   robot     every 1 ms: AsyncController::latest() -> CommandFilter::update(command,
//             base_R_camera, 1 ms) -> a base-frame velocity for the arm
//   gripper   WidthStreamer decides when a new width is worth a (blocking, on a Franka) move;
//             here the simulated fingers jump to it
// The loop ends when the controller has converged and the filter's output is at rest; the ball
// is then between the fingers, or the program says by how much it is not.
//
// The simulated arm advances one physics step (4 ms) at a time with the mean of that step's four
// 1 kHz outputs (World::substep, base frame): the Cartesian controller of the simulator holds a
// velocity for a physics step, as a robot's interpolates between its own cycles.
//
//   sim_grasp --model model.safetensors [--seconds S] [--lockstep]
//   sim_grasp --expert [--seconds S] [--lockstep]
//
// --expert runs the scripted expert on ground truth in place of a trained network (through the
// same Controller, so the same limits and statuses). By default the loop is paced in real time,
// as a robot's would be; --lockstep instead waits for each frame's command before moving on (fast
// and repeatable, for tests).
#include <Eigen/Geometry>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <string>
#include <thread>

#include "seegrasp/control/async_controller.hpp"
#include "seegrasp/control/command_filter.hpp"
#include "seegrasp/control/controller.hpp"
#include "seegrasp/control/width_streamer.hpp"
#include "seegrasp/eval/expert_policy.hpp"
#include "seegrasp/expert/generator_config.hpp"
#include "seegrasp/sim/camera.hpp"
#include "seegrasp/sim/inverse_kinematics.hpp"
#include "seegrasp/sim/panda.hpp"
#include "seegrasp/sim/world.hpp"

using namespace seegrasp;

namespace {

// The scripted expert on ground truth, standing in for a trained network when there is none.
// The camera thread publishes the true displacement with each frame; the network thread copies
// it when it ticks (under a mutex: the two threads share it).
class ExpertStandIn final : public control::Policy {
 public:
  explicit ExpertStandIn(double radius)
      : inner_(vision::IconicConfig{.size = 96, .channels = 1}, training_.field,
               training_.velocity_limit, &local_) {
    shared_.ball_radius = local_.ball_radius = radius;
  }
  void publish(const Eigen::Vector3d& camera_p_goal) {
    std::lock_guard<std::mutex> lock(mutex_);
    shared_.camera_p_goal = camera_p_goal;
  }
  vision::IconicConfig input() const override { return inner_.input(); }
  nn::LabelNormalization label_normalization() const override {
    return inner_.label_normalization();
  }
  void set_target(const cv::Mat& target) override { inner_.set_target(target); }
  std::array<float, 4> predict(const cv::Mat& current) override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      local_ = shared_;
    }
    return inner_.predict(current);
  }
  std::string describe() const override { return "expert stand-in"; }

 private:
  const expert::GeneratorConfig training_;
  eval::GroundTruth local_;
  eval::ExpertPolicy inner_;
  std::mutex mutex_;
  eval::GroundTruth shared_;
};

}  // namespace

int main(int argc, char** argv) {
  std::string model;
  bool use_expert = false, lockstep = false;
  double max_seconds = 10.0;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--model") == 0 && i + 1 < argc) {
      model = argv[++i];
    } else if (std::strcmp(argv[i], "--expert") == 0) {
      use_expert = true;
    } else if (std::strcmp(argv[i], "--lockstep") == 0) {
      lockstep = true;
    } else if (std::strcmp(argv[i], "--seconds") == 0 && i + 1 < argc) {
      max_seconds = std::atof(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: %s (--model M.safetensors | --expert) [--seconds S] [--lockstep]\n",
                   argv[0]);
      return 2;
    }
  }
  if (model.empty() == !use_expert) {
    std::fprintf(stderr, "%s: give exactly one of --model or --expert\n", argv[0]);
    return 2;
  }

  try {
    // ---- the "robot": the simulated Panda, a 4 cm ball on the table ----
    const double radius = 0.04;
    const expert::GeneratorConfig training;  // the width normalisation the models learnt
    sim::WorldConfig world_config;
    world_config.camera.resolution = 96;  // the quick network's input (a model's is set below)
    sim::SceneConfig scene;
    scene.object = sim::ObjectShape::sphere(radius);
    scene.path = sim::ObjectPath::fixed({0.45, 0.05, radius});
    const sim::RobotDescription robot = sim::panda::load();

    // ---- the controller, as an integrator makes it ----
    control::ControllerConfig config;
    config.object_width = 2.0 * radius;  // w_s: this object's width
    ExpertStandIn* stand_in = nullptr;   // owned by the controller
    std::unique_ptr<control::Controller> controller;
    if (use_expert) {
      config.max_width = training.gripper_max_width;  // n = 1 means this opening
      auto policy = std::make_unique<ExpertStandIn>(radius);
      stand_in = policy.get();
      controller = std::make_unique<control::Controller>(std::move(policy), config);
    } else {
      // max_width 0: the model's own; the camera and target disc it was trained with go into
      // the simulated cell.
      controller = std::make_unique<control::Controller>(control::Controller::load(model, config));
      const nn::ModelSetup& setup = controller->setup();
      world_config.camera.resolution = controller->iconic_config().size;
      world_config.camera.fov_deg = 0.5 * (setup.camera_fov_deg_min + setup.camera_fov_deg_max);
      world_config.target.radius_fraction = setup.target_radius_fraction;
    }
    config = controller->config();  // max_width resolved
    sim::World world(robot, world_config, scene);

    // Start 0.25 m above and 0.08 m beside the grasp position, looking straight down.
    const double reach = world.grasp_distance();
    const Eigen::Vector3d ball = scene.path.position(0.0);
    const Eigen::Isometry3d start = sim::camera_pose_looking_along(
        ball + Eigen::Vector3d(0.08, 0.0, reach + 0.25), Eigen::Vector3d(0, 0, -1),
        Eigen::Vector3d(0, -1, 0));
    const sim::IkResult ik = sim::solve_ik(world.kinematics(), world.camera_link(), start,
                                           sim::panda::start_configuration());
    if (!ik.success) throw std::runtime_error("the start pose is out of reach");
    world.set_finger_width(*config.max_width);
    world.reset(ik.q);
    world.set_held_orientation(start.linear());

    control::AsyncController async(std::move(*controller));
    control::CommandFilter filter(config);
    control::WidthStreamer streamer;

    cv::Mat mask;
    const double period = world.control_period();  // 0.04 s
    const int ms_per_tick = static_cast<int>(std::lround(period / 1e-3));
    const int ms_per_step = ms_per_tick / world_config.substeps_per_tick;  // 4 ms at 250 Hz
    const auto wall_start = std::chrono::steady_clock::now();
    control::FilteredCommand out;
    long moves = 0;
    while (world.time() < max_seconds) {
      // Camera: a frame now; the network thread takes it from here.
      if (stand_in) stand_in->publish(world.camera_p_object() - reach * Eigen::Vector3d::UnitZ());
      world.render_object_mask(mask);
      const std::uint64_t before = async.latest().sequence;
      async.submit(control::Observation::from_mask(mask, vision::MaskEncoding::Coverage),
                   world.time());
      if (lockstep) {
        // Wait until this frame's command is in the mailbox (this thread is its one reader).
        while (async.latest().sequence == before) std::this_thread::yield();
      }
      // Robot: the 1 kHz loop for one camera period.
      const double tick_start = world.time();
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (int m = 0; m < ms_per_tick; ++m) {
        // The camera's rotation in the base frame, as the robot reports it every cycle.
        out = filter.update(async.latest(), world.base_T_camera().linear(), 1e-3);
        sum += out.base_linear_velocity;
        const double now = tick_start + (m + 1) * 1e-3;
        if (auto w = streamer.update(out.gripper_width, now)) {
          world.set_finger_width(*w);  // Gripper::move(*w, config.max_width_speed) on a Franka
          ++moves;
        }
        if ((m + 1) % ms_per_step == 0) {
          world.substep(sum / ms_per_step, sim::World::Frame::Base);
          sum.setZero();
        }
        if (!lockstep) {
          std::this_thread::sleep_until(wall_start + std::chrono::duration<double>(now));
        }
      }
      if (out.status == control::Status::Converged && out.at_rest) break;
    }
    async.stop();

    const Eigen::Vector3d error = world.base_p_object() - world.base_p_grasp();
    std::printf("sim_grasp (%s): %s after %.2f s, ball %.1f mm from the grasp point, width "
                "%.1f mm (object %.1f mm), %ld gripper moves, %llu network ticks\n",
                use_expert ? "expert stand-in" : model.c_str(), control::to_string(out.status),
                world.time(), error.norm() * 1e3, out.gripper_width * 1e3,
                config.object_width * 1e3, moves,
                static_cast<unsigned long long>(async.ticks()));
    const bool grasped = out.status == control::Status::Converged && error.norm() <= radius / 4;
    std::printf("%s\n", grasped ? "grasped" : "not grasped");
    return grasped ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sim_grasp: %s\n", e.what());
    return 1;
  }
}
