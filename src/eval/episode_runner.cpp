#include "seegrasp/eval/episode_runner.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <numbers>
#include <optional>

#include "seegrasp/control/command_filter.hpp"
#include "seegrasp/control/observation.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/eval/expert_policy.hpp"
#include "seegrasp/eval/ibvs_policy.hpp"
#include "seegrasp/eval/sequential_policy.hpp"
#include "seegrasp/expert/demo_generator.hpp"
#include "seegrasp/nn/inference_session.hpp"
#include "seegrasp/sim/inverse_kinematics.hpp"
#include "seegrasp/sim/panda.hpp"
#include "seegrasp/vision/target_image.hpp"

namespace seegrasp::eval {

const char* to_string(Outcome outcome) {
  switch (outcome) {
    case Outcome::Grasped:
      return "grasped";
    case Outcome::GraspedTracking:
      return "grasped while tracking";
    case Outcome::TableCollision:
      return "fingers in the table";
    case Outcome::ConvergedOffTarget:
      return "converged off target";
    case Outcome::LostTarget:
      return "lost the target";
    case Outcome::Timeout:
      return "timeout";
    case Outcome::Standstill:
      return "standstill";
    case Outcome::StartFailed:
      return "start unreachable";
  }
  return "?";
}

namespace {

constexpr double kFilterDt = 1e-3;  // s: the 1 kHz stage's cycle (libfranka's)

// The camera's rotation turned about its optical axis (by at most 90 deg) so that its y axis, the
// fingers' closing direction, lies along the table's level line: perpendicular to both the
// optical axis and the table's normal. Unchanged when the two are parallel (no tilt to follow).
Eigen::Matrix3d fingers_along_level_line(const Eigen::Isometry3d& base_T_camera,
                                         const sim::TableConfig& table) {
  const Eigen::Matrix3d r = base_T_camera.linear();
  const Eigen::Vector3d axis = r.col(2);
  const Eigen::Vector3d level = axis.cross(table.normal());
  if (level.norm() < 1e-9) return r;
  const Eigen::Vector3d y = r.col(1);
  // Angle from y to the level line about the axis, folded into [-90, 90] deg (either sign of
  // the line closes the fingers the same way).
  double angle = std::atan2(axis.dot(y.cross(level)), y.dot(level));
  if (angle > std::numbers::pi / 2) angle -= std::numbers::pi;
  if (angle < -std::numbers::pi / 2) angle += std::numbers::pi;
  return Eigen::AngleAxisd(angle, axis).toRotationMatrix() * r;
}

// Per-episode draws other than the start (tilt azimuth, motion), on their own stream.
std::uint64_t extra_stream_seed(std::uint64_t seed) {
  std::uint64_t state = seed ^ 0x6576616c2d657874ULL;  // "eval-ext"
  return splitmix64(state);
}

vision::IconicConfig input_for(const EvalConfig& config, const nn::Model* model) {
  if (config.controller == ControllerKind::Policy) {
    if (model == nullptr) {
      throw ConfigError("EpisodeRunner: the policy controller needs its model loaded");
    }
    const nn::Architecture& a = model->architecture;
    if (a.input_size == 0) {
      throw FormatError(config.model.string() +
                        ": the model does not record its input size: expected a model written "
                        "by seegrasp train");
    }
    return vision::IconicConfig{.size = a.input_size, .channels = a.input_channels()};
  }
  return vision::IconicConfig{.size = config.image_size > 0 ? config.image_size : 96,
                              .channels = 1};
}

bool on_table(Scenario scenario) { return scenario != Scenario::Side; }

// The ball's velocity on its path now (m/s, base frame): a central difference over 1 ms, exact
// for a line, within 1e-7 relative on the evaluation's circles.
Eigen::Vector3d ball_velocity(const sim::World& world) {
  const sim::BallTrajectory& path = world.scene().ball;
  if (path.kind() == sim::BallTrajectory::Kind::Fixed) return Eigen::Vector3d::Zero();
  constexpr double h = 5e-4;  // s
  const double t = world.time();
  return (path.position(t + h) - path.position(t - h)) / (2.0 * h);
}

}  // namespace

struct EpisodeRunner::Impl {
  EvalConfig config;
  std::shared_ptr<const nn::Model> model;
  vision::IconicConfig input;
  expert::GeneratorConfig sampling;
  expert::DemoGenerator sampler;
  sim::World world;
  cv::Mat mask;
  sim::KinematicState ik_workspace;
  // The network's own output at the end of an episode (gamma, e_w), from the image it last saw.
  std::optional<nn::InferenceSession> probe;
  cv::Mat target;      // the fixed target image at the input size
  cv::Mat last_input;  // copy of the Controller's input on the last tick that ran the policy

  Impl(const EvalConfig& c, const sim::RobotDescription& robot,
       std::shared_ptr<const nn::Model> m)
      : config(c),
        model(std::move(m)),
        input(input_for(c, model.get())),
        sampling(sampling_config(c, input.size)),
        sampler(sampling, robot),
        world(robot, sampling.world, sim::SceneConfig{.table = sampling.ball.table}),
        ik_workspace(world.kinematics().make_state()) {
    // The 1 kHz stage drives the arm one physics step at a time: each step must span whole
    // milliseconds (250 Hz: 4 ms).
    const double ms_per_step = 1000.0 / sampling.world.physics_rate_hz;
    if (std::abs(ms_per_step - std::round(ms_per_step)) > 1e-9 || ms_per_step < 1.0) {
      throw ConfigError("EpisodeRunner: physics_rate_hz = " +
                        std::to_string(sampling.world.physics_rate_hz) +
                        ": expected a rate that divides 1000 Hz (the 1 kHz command filter)");
    }
    vision::render_target_image(input, sampling.world.target, target);
    if (config.controller == ControllerKind::Policy) {
      probe.emplace(*model, nn::InferenceOptions{.threads = 1});
      probe->set_target(view(target));
    }
  }

  static nn::ImageView view(const cv::Mat& m) {
    return nn::ImageView{m.data, m.rows, m.cols, m.channels(), static_cast<std::ptrdiff_t>(m.step)};
  }

  control::ControllerConfig controller_config(double radius) const {
    control::ControllerConfig cc = config.limits;
    cc.object_width = 2.0 * radius;
    // The width label's normalisation: n = 1 is the generator's fully open gripper.
    cc.max_width = sampling.gripper_max_width;
    cc.period = world.control_period();
    cc.inference_threads = 1;
    if (config.precision) cc.stop_speed = 0.0;
    cc.validate();
    return cc;
  }

  control::Controller make_controller(const control::ControllerConfig& cc, double radius,
                                      GroundTruth* truth) const {
    switch (config.controller) {
      case ControllerKind::Policy:
        return control::Controller::load(config.model.string(), cc);
      case ControllerKind::Expert:
        return control::Controller(
            std::make_unique<ExpertPolicy>(input, sampling.field, sampling.velocity_limit, truth,
                                           config.expert_feed_forward),
            cc);
      case ControllerKind::Sequential:
        return control::Controller(
            std::make_unique<SequentialPolicy>(std::make_unique<ExpertPolicy>(
                input, sampling.field, sampling.velocity_limit, truth, config.expert_feed_forward)),
            cc);
      case ControllerKind::Ibvs:
        return control::Controller(
            std::make_unique<IbvsPolicy>(input, config.fov_deg, radius, config.ibvs,
                                         sampling.world.target),
            cc);
    }
    throw ConfigError("EpisodeRunner: unknown controller");
  }

  // The ball's path for this episode, starting at `start` on `table`.
  sim::BallTrajectory trajectory(const Eigen::Vector3d& start, const sim::TableConfig& table,
                                 std::uint64_t index, Rng& rng) const {
    const double direction = rng.uniform(0.0, 2.0 * std::numbers::pi);
    if (config.scenario != Scenario::Dynamic || config.target_speed == 0.0) {
      return sim::BallTrajectory::fixed(start);
    }
    const bool circle =
        config.motion == Motion::Circle || (config.motion == Motion::Mixed && index % 2 == 1);
    const Eigen::Vector3d n = table.normal();
    if (!circle) {
      // A horizontal direction, moved into the (possibly tilted) table plane.
      Eigen::Vector3d d(std::cos(direction), std::sin(direction), 0.0);
      d -= d.dot(n) * n;
      d.normalize();
      return sim::BallTrajectory::line(start, config.target_speed * d);
    }
    // Alternate the sense of rotation; place the centre so that the circle starts at `start`.
    const double speed = (index / 2) % 2 == 0 ? config.target_speed : -config.target_speed;
    const sim::BallTrajectory probe_circle = sim::BallTrajectory::circle(
        start, config.circle_radius, speed, n, direction);
    const Eigen::Vector3d offset = probe_circle.position(0.0) - start;
    return sim::BallTrajectory::circle(start - offset, config.circle_radius, speed, n, direction);
  }

  EpisodeResult run(std::uint64_t index, const EpisodeOptions& options) {
    EpisodeResult r;
    r.index = index;
    const expert::DemoStart start = sampler.sample_start(start_stream_seed(config.seed), index);
    const double radius = start.ball_radius;
    r.ball_radius = radius;
    r.object_width = 2.0 * radius;
    r.ring = start.ring;
    r.start_distance = start.camera_p_goal.norm();
    r.base_p_ball_start = start.base_p_ball;

    Rng rng = Rng::for_item(extra_stream_seed(config.seed), index);
    sim::SceneConfig scene;
    scene.ball_radius = radius;
    scene.table = sampling.ball.table;
    const double azimuth = rng.uniform(0.0, 360.0);
    Eigen::Isometry3d base_T_start = start.base_T_camera;
    if (on_table(config.scenario) && config.tilt_deg > 0.0) {
      // The table leans about the ball's contact point, so the ball stays where it was drawn
      // (the start pose is still valid).
      scene.table.tilt_deg = config.tilt_deg;
      scene.table.tilt_azimuth_deg = azimuth;
      scene.table.pivot = start.base_p_ball - radius * scene.table.normal();
      r.tilt_azimuth_deg = azimuth;
      if (config.align_fingers) {
        base_T_start.linear() = fingers_along_level_line(base_T_start, scene.table);
      }
    }

    // The same IK call the generator makes for this start (its seed and defaults).
    const sim::IkResult ik = sim::solve_ik(world.kinematics(), world.camera_link(), base_T_start,
                                           sim::panda::start_configuration(), {}, &ik_workspace);
    if (!ik.success) {
      r.outcome = Outcome::StartFailed;
      return r;
    }
    scene.ball = trajectory(start.base_p_ball, scene.table, index, rng);
    scene.start_q = Eigen::VectorXd(ik.q);
    world.set_scene(scene);
    const control::ControllerConfig cc = controller_config(radius);
    world.set_finger_width(cc.max_width);
    world.reset(ik.q, 0.0);
    world.set_held_orientation(base_T_start.linear());
    r.grasp_distance = world.grasp_distance();

    GroundTruth truth;
    truth.ball_radius = radius;
    control::Controller controller =
        options.make_policy
            ? control::Controller(options.make_policy(PolicyRequest{
                                      .index = index, .input = input, .truth = &truth,
                                      .ball_radius = radius}),
                                  cc)
            : make_controller(cc, radius, &truth);
    control::CommandFilter filter(cc);

    const double period = world.control_period();
    const int ms_per_tick = static_cast<int>(std::lround(period / kFilterDt));
    const int ms_per_substep = ms_per_tick / world.config().substeps_per_tick;
    const long latency_ms = std::lround(config.latency_s / kFilterDt);
    const int max_ticks = static_cast<int>(std::ceil(config.max_time_s / period - 1e-9));
    const SuccessCriteria& rule = config.success;
    const double tolerance = rule.position_tolerance(radius);
    const int lost_ticks = std::max(1, static_cast<int>(std::ceil(rule.lost_target_s / period)));

    std::deque<std::pair<long, control::Command>> in_flight;  // (ready at ms, command)
    control::Command available;                                // what the 1 kHz loop has
    MotionPeaks command_peaks, arm_peaks;
    std::vector<Eigen::Vector3d> positions;
    std::vector<double> times, widths, distances;
    std::vector<Eigen::Vector3d> commands;
    positions.reserve(static_cast<std::size_t>(max_ticks) + 1);
    r.ticks.reserve(static_cast<std::size_t>(max_ticks));
    const bool has_probe = probe.has_value();
    bool policy_ran = false;
    int hold = 0, off_target = 0, undetected = 0, still = 0;
    double hold_start = kNaN;
    bool ended = false;
    TickRecord last;

    for (int k = 0; k < max_ticks && !ended; ++k) {
      const Eigen::Isometry3d base_T_camera = world.base_T_camera();
      // The goal (the camera at its grasp pose) is where the ball centre - grasp point puts it.
      const Eigen::Vector3d camera_p_goal =
          world.camera_p_ball() - r.grasp_distance * Eigen::Vector3d::UnitZ();
      truth.camera_p_goal = camera_p_goal;
      truth.camera_v_ball = base_T_camera.linear().transpose() * ball_velocity(world);

      // The camera frame and the network thread's tick.
      world.render_ball_mask(mask);
      const control::Observation observation =
          control::Observation::from_mask(mask, vision::MaskEncoding::Coverage);
      const bool was_converged = controller.converged();
      const control::Command command = controller.tick(observation, period);
      // The policy ran this tick if the controller followed it or latched on its output now.
      const bool evaluated = command.status == control::Status::Approaching ||
                             (!was_converged && controller.converged());
      if (evaluated) {
        policy_ran = true;
        if (has_probe) controller.last_input().copyTo(last_input);
      }

      TickRecord t;
      t.time = world.time();
      t.command = command.linear_velocity;
      t.width = command.gripper_width;
      t.status = command.status;
      t.detected = observation.has_detection();
      t.base_p_camera = base_T_camera.translation();
      t.base_p_grasp = world.base_p_grasp();
      t.base_p_ball = world.base_p_ball();
      t.camera_error = camera_p_goal;  // ball centre - grasp point
      positions.push_back(t.base_p_camera);
      times.push_back(t.time);
      commands.push_back(t.command);
      widths.push_back(t.width);
      distances.push_back(camera_p_goal.norm());
      if (std::isnan(r.time_to_converge_s) && command.status == control::Status::Converged) {
        r.time_to_converge_s = t.time;
      }

      // ---- the success rule on this frame (success_criteria.hpp) ----
      const double error = camera_p_goal.norm();
      const bool position_ok = error <= tolerance;
      const bool width_ok = std::abs(command.gripper_width - r.object_width) <= rule.width_tolerance;
      undetected = command.status == control::Status::NoTarget ? undetected + 1 : 0;
      if (!config.precision) {
        // Static and side: the grasp is judged at convergence (the arm stopping, the gripper
        // closed). Dynamic: also while tracking -- a ball that keeps moving faster than
        // stop_speed never lets the stop rule latch, but fingers closed at the object's width
        // around it hold it all the same.
        const bool judged = controller.converged() || config.scenario == Scenario::Dynamic;
        hold = judged && position_ok && width_ok ? hold + 1 : 0;
        if (hold == 1) hold_start = t.time;
        off_target = controller.converged() && width_ok && !position_ok ? off_target + 1 : 0;
        if (hold >= rule.hold_ticks) {
          r.time_to_grasp_s = hold_start;
          r.outcome = controller.converged() ? Outcome::Grasped : Outcome::GraspedTracking;
          ended = true;
        } else if (off_target >= rule.hold_ticks) {
          r.outcome = Outcome::ConvergedOffTarget;
          ended = true;
        }
      }
      if (!ended && undetected >= lost_ticks) {
        r.outcome = Outcome::LostTarget;
        ended = true;
      }
      // Standing still with the ball in view (a lost target also stops the arm: not the same).
      if (!ended && config.precision && still >= rule.standstill_ticks && undetected == 0) {
        r.outcome = Outcome::Standstill;
        r.standstill = true;
        ended = true;
      }
      r.ticks.push_back(t);
      last = t;
      if (options.observer) {
        options.observer->on_tick(TickView{world, controller, command, mask, r});
      }
      if (ended) break;

      // ---- the 1 kHz loop for one period, the arm one physics step per ms_per_substep ----
      in_flight.emplace_back(static_cast<long>(k) * ms_per_tick + latency_ms, command);
      Eigen::Vector3d tick_sum = Eigen::Vector3d::Zero(), step_sum = Eigen::Vector3d::Zero();
      for (int m = 0; m < ms_per_tick; ++m) {
        const long now = static_cast<long>(k) * ms_per_tick + m;
        while (!in_flight.empty() && in_flight.front().first <= now) {
          available = in_flight.front().second;
          in_flight.pop_front();
        }
        // The rotation as the robot reports it now (libfranka: O_T_EE every millisecond).
        const control::FilteredCommand out =
            filter.update(available, world.base_T_camera().linear(), kFilterDt);
        command_peaks.add(out.linear_velocity, kFilterDt);
        tick_sum += out.linear_velocity;
        step_sum += out.linear_velocity;
        world.set_finger_width(out.gripper_width);
        if ((m + 1) % ms_per_substep == 0) {
          // One physics step holds the mean of its milliseconds' outputs (base frame).
          world.substep(step_sum / ms_per_substep, sim::World::Frame::Base);
          step_sum.setZero();
        }
      }
      r.ticks.back().sent_mean = tick_sum / ms_per_tick;
      const double moved =
          (world.base_T_camera().translation() - base_T_camera.translation()).norm();
      still = moved < rule.standstill_speed * period ? still + 1 : 0;
    }
    if (!ended) r.outcome = Outcome::Timeout;

    // ---- the end: where the ball is relative to the grasp point, and the width ----
    r.duration_s = last.time;
    r.final_error = last.camera_error.norm();
    r.camera_final_error = last.camera_error;
    r.final_width = last.width;
    if (on_table(config.scenario)) {
      r.table_clearance = fingertip_table_clearance(rule, world.base_T_camera(), last.base_p_grasp,
                                                    last.width, scene.table);
    }
    if (config.precision) {
      const bool width_ok = std::abs(last.width - r.object_width) <= rule.width_tolerance;
      r.success = r.standstill && r.final_error <= tolerance && width_ok;
    } else {
      r.success = r.outcome == Outcome::Grasped || r.outcome == Outcome::GraspedTracking;
    }
    if (r.success && on_table(config.scenario) && r.table_clearance < rule.table_clearance) {
      r.success = false;
      r.outcome = Outcome::TableCollision;
    }

    // ---- the paper's metrics on the policy's own last output ----
    if (policy_ran) {
      std::array<float, 4> raw{};
      nn::LabelNormalization normalization = controller.policy().label_normalization();
      bool have = false;
      if (has_probe) {
        raw = probe->predict(view(last_input));
        have = true;
      } else if (const auto* recorder = dynamic_cast<const RecordsOutput*>(&controller.policy())) {
        raw = recorder->last_output();
        have = true;
      }
      if (have) {
        const std::array<double, 4> physical = normalization.to_physical(raw);
        r.gamma = gamma_metric(Eigen::Vector3d(physical[0], physical[1], physical[2]));
        // The width output is already the normalised opening n = (w - w_s) / (w_max - w_s).
        r.ew = physical[3];
      }
    }

    // ---- synergy and motion ----
    const SynergyNormalization sn{.max_speed = cc.max_speed,
                                  .max_width_speed = cc.max_width_speed};
    r.synergy = synergy_curve(times, commands, widths, distances, sn);
    std::vector<double> s, d;
    double far_max = kNaN, near_sum = 0;
    int near_count = 0;
    for (const SynergySample& x : r.synergy) {
      s.push_back(x.synergy);
      d.push_back(x.distance);
      if (x.distance > kSynergyNearDistance) {
        far_max = std::isnan(far_max) ? x.synergy : std::max(far_max, x.synergy);
      } else {
        near_sum += x.synergy;
        ++near_count;
      }
    }
    r.synergy_rank_correlation = spearman(s, d);
    r.synergy_max_far = far_max;
    r.synergy_mean_near = near_count > 0 ? near_sum / near_count : kNaN;
    r.path_length = path_length(positions);
    r.peak_accel_command = command_peaks.peak_acceleration();
    r.peak_jerk_command = command_peaks.peak_jerk();
    r.peak_speed_command = command_peaks.peak_speed();
    for (std::size_t k = 1; k < positions.size(); ++k) {
      arm_peaks.add((positions[k] - positions[k - 1]) / period, period);
    }
    r.peak_accel_arm = arm_peaks.peak_acceleration();
    r.peak_jerk_arm = arm_peaks.peak_jerk();
    if (!options.keep_trace) {
      r.ticks.clear();
      r.ticks.shrink_to_fit();
    }
    return r;
  }
};

EpisodeRunner::EpisodeRunner(const EvalConfig& config, const sim::RobotDescription& robot,
                             std::shared_ptr<const nn::Model> model)
    : impl_(std::make_unique<Impl>(config, robot, std::move(model))) {}
EpisodeRunner::~EpisodeRunner() = default;
EpisodeRunner::EpisodeRunner(EpisodeRunner&&) noexcept = default;
EpisodeRunner& EpisodeRunner::operator=(EpisodeRunner&&) noexcept = default;

EpisodeResult EpisodeRunner::run(std::uint64_t index, const EpisodeOptions& options) {
  return impl_->run(index, options);
}

const EvalConfig& EpisodeRunner::config() const { return impl_->config; }
vision::IconicConfig EpisodeRunner::input() const { return impl_->input; }

}  // namespace seegrasp::eval
