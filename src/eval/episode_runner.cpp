#include "seegrasp/eval/episode_runner.hpp"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "arm_driver.hpp"
#include "clutter.hpp"
#include "seegrasp/control/observation.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/core/warning.hpp"
#include "seegrasp/eval/camera_source.hpp"
#include "seegrasp/eval/episode_metrics.hpp"
#include "seegrasp/eval/expert_policy.hpp"
#include "seegrasp/eval/grasp_judge.hpp"
#include "seegrasp/eval/ibvs_policy.hpp"
#include "seegrasp/eval/observation_source.hpp"
#include "seegrasp/eval/records_output.hpp"
#include "seegrasp/eval/sequential_policy.hpp"
#include "seegrasp/expert/demo_generator.hpp"
#include "seegrasp/expert/hand_turn.hpp"
#include "seegrasp/expert/top_clearance.hpp"
#include "seegrasp/nn/inference_session.hpp"
#include "seegrasp/sim/grasp_axis.hpp"
#include "seegrasp/sim/inverse_kinematics.hpp"
#include "seegrasp/sim/object_shape.hpp"
#include "seegrasp/sim/panda.hpp"
#include "seegrasp/vision/target_image.hpp"

namespace seegrasp::eval {

namespace {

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

// The clutter scenario's neighbours, on a stream of their own.
std::uint64_t clutter_stream_seed(std::uint64_t seed) {
  std::uint64_t state = seed ^ 0x636c75747465722dULL;  // "clutter-"
  return splitmix64(state);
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
    return control::iconic_input_of(*model);
  }
  return vision::IconicConfig{.size = config.image_size > 0 ? config.image_size : 96,
                              .channels = 1};
}

bool on_table(Scenario scenario) { return scenario != Scenario::Side; }

// The size bins success is reported in: each size class's smaller and larger half.
struct ObjectSamplingBins {
  double min, max;
  int count;
  int of(double size) const {
    const int b = static_cast<int>(std::floor((size - min) / (max - min) * count));
    return max > min ? std::clamp(b, 0, count - 1) : 0;
  }
  double lower(int bin) const { return min + (max - min) * bin / count; }
};

ObjectSamplingBins size_bins(const expert::GeneratorConfig& g) {
  return {g.object.radius_min, g.object.radius_max, 2 * g.size_classes};
}

// The model with a setup: its own, or the documented defaults for an older file (said once).
std::shared_ptr<const nn::Model> with_setup(std::shared_ptr<const nn::Model> model,
                                            const EvalConfig& config) {
  if (!model || model->setup) return model;
  auto filled = std::make_shared<nn::Model>(*model);
  filled->setup = nn::ModelSetup{};
  warn(config.model.string() +
       ": the model does not record what it was trained for (written "
       "before model files carried their setup): evaluating it with " +
       filled->setup->to_string() + ", the defaults of that time (docs/model_format.md)");
  return filled;
}

const nn::ModelSetup* setup_of(const std::shared_ptr<const nn::Model>& model) {
  return model && model->setup ? &*model->setup : nullptr;
}

}  // namespace

std::shared_ptr<const nn::Model> load_policy_model(const EvalConfig& config) {
  if (config.controller != ControllerKind::Policy) return nullptr;
  return with_setup(std::make_shared<const nn::Model>(nn::load_model(config.model)), config);
}

namespace {

// What an episode's start put in place: the scene, the arm at its start pose, the settings of
// the controller for this object.
struct EpisodeSetup {
  expert::DemoStart start;
  sim::SceneConfig scene;
  Eigen::Isometry3d base_T_start = Eigen::Isometry3d::Identity();
  control::ControllerConfig cc;
  double closing_width = 0.0;  // m, the controller's w_s
  double rest_z = 0.0;         // m, the object's height at rest
};

// The controller of an episode and, for a baseline, its policy, which records its own output.
struct EpisodeController {
  control::Controller controller;
  const RecordsOutput* recorder = nullptr;
};

// Where the approach loop ended.
struct ApproachEnd {
  control::Command command;
  TickRecord last;
  bool policy_ran = false;
  ApproachTrace trace;
};

}  // namespace

struct EpisodeRunner::Impl {
  std::shared_ptr<const nn::Model> model;
  EvalConfig config;
  vision::IconicConfig input;
  expert::GeneratorConfig sampling;
  expert::DemoGenerator sampler;
  sim::World world;
  std::unique_ptr<ObservationSource> source;
  sim::KinematicState ik_workspace;
  // The network's own output at the end of an episode (gamma, e_w), from the image it last saw.
  std::optional<nn::InferenceSession> probe;
  cv::Mat target;      // the fixed target image at the input size
  cv::Mat last_input;  // copy of the Controller's input on the last tick that ran the policy

  static sim::WorldConfig world_config(const EvalConfig& c, const expert::GeneratorConfig& g) {
    sim::WorldConfig w = g.world;
    w.gripper = c.gripper;
    return w;
  }

  Impl(const EvalConfig& c, const sim::RobotDescription& robot, std::shared_ptr<const nn::Model> m)
      : model(c.controller == ControllerKind::Policy ? with_setup(std::move(m), c) : nullptr),
        config(resolve_model_cell(c, setup_of(model))),
        input(input_for(config, model.get())),
        sampling(sampling_config(config, input.size, setup_of(model))),
        sampler(sampling, robot),
        world(robot, world_config(c, sampling), sim::SceneConfig{.table = sampling.object.table}),
        source(make_observation_source(c)),
        ik_workspace(world.kinematics().make_state()) {
    vision::render_target_image(input, sampling.world.target, target);
    if (config.controller == ControllerKind::Policy) {
      if (model->architecture.yaw_output) {
        config.turn_hand = true;
      } else if (config.turn_hand) {
        throw ConfigError(config.model.string() +
                          ": the model has no yaw output, so it cannot turn the hand "
                          "(EvalConfig.turn_hand): train one on a dataset made with "
                          "seegrasp generate --turn-hand");
      }
    }
    if (config.controller == ControllerKind::Policy) {
      probe.emplace(*model, nn::InferenceOptions{.threads = 1});
      probe->set_target(view(target));
    }
  }

  static nn::ImageView view(const cv::Mat& m) {
    return nn::ImageView{m.data, m.rows, m.cols, m.channels(), static_cast<std::ptrdiff_t>(m.step)};
  }

  bool physical() const { return config.gripper == sim::WorldConfig::Gripper::Physical; }

  // The integrator's settings for this object: w_s its width across the fingers (physical: plus
  // the closing clearance; a wider object than the hand opens is refused here, never clamped),
  // w_max the hand's opening (the width label's n = 1).
  control::ControllerConfig controller_config(double object_width) const {
    control::ControllerConfig cc = config.limits;
    cc.object_width = object_width;
    cc.max_width = sampling.gripper_max_width;
    cc.camera_fov_deg = sampling.world.camera.fov_deg;  // a per-camera-target model's disc
    cc.period_s = world.control_period();
    cc.inference_threads = 1;
    if (config.precision) cc.stop_speed = 0.0;
    cc.validate();
    return cc;
  }

  // The baselines' policies record their own last output; the network's is probed instead.
  EpisodeController make_controller(const control::ControllerConfig& cc, double radius,
                                    double object_width, const vision::TargetImageConfig& target_disc,
                                    GroundTruth* truth) const {
    // A practitioner's pre-shaped hand: the object's width plus the margin, as a width fraction.
    const double preshaped = std::clamp((object_width + config.preshape_margin - cc.object_width) /
                                            (*cc.max_width - cc.object_width),
                                        0.0, 1.0);
    const auto baseline = [&](auto policy) {
      const RecordsOutput* recorder = policy.get();
      return EpisodeController{control::Controller(std::move(policy), cc), recorder};
    };
    const auto expert = [&] {
      auto p = std::make_unique<ExpertPolicy>(input, sampling.field, sampling.velocity_limit, truth,
                                              config.expert_feed_forward);
      p->turn_hand = config.turn_hand;
      return p;
    };
    switch (config.controller) {
      case ControllerKind::Policy:
        return {control::Controller::from_model(model, cc, config.model.string()), nullptr};
      case ControllerKind::Expert:
        return baseline(expert());
      case ControllerKind::Sequential: {
        const double held = config.sequential_open ? 1.0 : preshaped;
        if (!config.sequential_trigger) {
          return baseline(std::make_unique<SequentialPolicy>(expert(), held));
        }
        return baseline(std::make_unique<SequentialPolicy>(
            expert(), held, *config.sequential_trigger,
            DiscFeatures(input.size, config.fov_deg, target_disc)));
      }
      case ControllerKind::Ibvs: {
        IbvsConfig ibvs = config.ibvs;
        if (config.ibvs_close_on_converge) ibvs.close_tolerance = 0.0;
        return baseline(std::make_unique<IbvsPolicy>(
            input, config.fov_deg, radius, ibvs, target_disc,
            config.ibvs_close_on_converge ? 1.0 : preshaped));
      }
    }
    throw ConfigError("EpisodeRunner: unknown controller");
  }

  // The object's path for this episode (the plate's, with the physical gripper), starting at
  // `start` on `table`.
  sim::ObjectPath trajectory(const Eigen::Vector3d& start, const sim::TableConfig& table,
                             std::uint64_t index, Rng& rng) const {
    const double direction = rng.uniform(0.0, 2.0 * std::numbers::pi);
    if (config.scenario != Scenario::Dynamic || config.target_speed == 0.0) {
      return sim::ObjectPath::fixed(start);
    }
    const bool circle =
        config.motion == Motion::Circle || (config.motion == Motion::Mixed && index % 2 == 1);
    const Eigen::Vector3d n = table.normal();
    if (!circle) {
      // A horizontal direction, moved into the (possibly tilted) table plane.
      Eigen::Vector3d d(std::cos(direction), std::sin(direction), 0.0);
      d -= d.dot(n) * n;
      d.normalize();
      return sim::ObjectPath::line(start, config.target_speed * d);
    }
    // Alternate the sense of rotation; place the centre so that the circle starts at `start`.
    const double speed = (index / 2) % 2 == 0 ? config.target_speed : -config.target_speed;
    const sim::ObjectPath probe_circle =
        sim::ObjectPath::circle(start, config.circle_radius, speed, n, direction);
    const Eigen::Vector3d offset = probe_circle.position(0.0) - start;
    return sim::ObjectPath::circle(start - offset, config.circle_radius, speed, n, direction);
  }

  sim::SupportConfig::Kind support() const {
    if (config.scenario == Scenario::Side) return sim::SupportConfig::Kind::Pedestal;
    if (config.scenario == Scenario::Dynamic && config.target_speed > 0) {
      return sim::SupportConfig::Kind::Plate;
    }
    return sim::SupportConfig::Kind::Table;
  }

  // What one physics step did to the object and the hand.
  StepFacts facts(double rest_z) const {
    StepFacts f;
    f.time = world.time();
    const Eigen::Vector3d p = world.base_p_object();
    f.displacement = (p - world.base_p_object_undisturbed()).norm();
    const sim::ContactReport& c = world.contacts();
    f.robot_support_force = c.robot_support_force;
    f.hand_object_force = c.hand_object_force;
    f.left_pad_force = c.left_pad_force;
    f.right_pad_force = c.right_pad_force;
    f.neighbour_force = c.robot_neighbour_force;
    f.rise = p.z() - rest_z;
    return f;
  }

  TickRecord record(const control::Command& command, bool detected, double grasp_distance,
                    EpisodePhase phase) const {
    TickRecord t;
    const Eigen::Isometry3d& camera = world.base_T_camera();
    t.time = world.time();
    t.command = command.camera_linear_velocity;
    t.width = command.gripper_width;
    t.status = command.status;
    t.detected = detected;
    t.base_p_camera = camera.translation();
    t.base_p_grasp = world.base_p_grasp();
    t.base_p_ball = world.base_p_object();
    t.camera_error = world.camera_p_grasp_point() - grasp_distance * Eigen::Vector3d::UnitZ();
    t.phase = phase;
    t.finger_width = world.finger_width();
    t.grasp_force = world.contacts().grasp_force();
    return t;
  }

  EpisodeResult run(std::uint64_t index, const EpisodeOptions& options);
  std::optional<EpisodeSetup> set_up(std::uint64_t index, EpisodeResult& r);
  sim::SceneConfig draw_scene(const expert::DemoStart& start, std::uint64_t index, Rng& rng,
                              Eigen::Isometry3d& base_T_start, EpisodeResult& r) const;
  EpisodeController controller_for(const EpisodeSetup& setup, std::uint64_t index,
                                   const EpisodeOptions& options, GroundTruth& truth) const;
  GraspJudge judge_for(const EpisodeSetup& setup) const;
  ApproachEnd approach(const EpisodeSetup& setup, control::Controller& controller,
                       detail::ArmDriver& driver, GraspJudge& judge, GroundTruth& truth,
                       const EpisodeOptions& options, EpisodeResult& r);
  void record_outcome(EpisodeResult& r, GraspJudge& judge, const EpisodeSetup& setup,
                      const TickRecord& last);
  void paper_metrics(EpisodeResult& r, const EpisodeController& ec, bool policy_ran);
  void grasp_and_lift(EpisodeResult& r, GraspJudge& judge, detail::ArmDriver& driver,
                      control::Command last, double rest_z, const EpisodeOptions& options,
                      control::Controller& controller, GroundTruth& truth);
};

EpisodeResult EpisodeRunner::Impl::run(std::uint64_t index, const EpisodeOptions& options) {
  EpisodeResult r;
  r.index = index;
  const std::optional<EpisodeSetup> setup = set_up(index, r);
  if (!setup) {
    r.outcome = Outcome::StartFailed;
    return r;
  }
  GroundTruth truth;
  truth.ball_radius = setup->start.ball_radius;
  // On the controller's width scale (its w_s is the closing width), as the generator keeps it.
  truth.top_clearance =
      expert::top_clearance(setup->start.object, setup->start.object_width, setup->cc.object_width,
                            *setup->cc.max_width, sampling.grasp_margin);
  EpisodeController ec = controller_for(*setup, index, options, truth);
  if (probe && sampling.bracket()) probe->set_target(view(ec.controller.target_image()));
  detail::ArmDriver driver(world, setup->cc, config.latency_s);
  source->begin_episode(index);
  GraspJudge judge = judge_for(*setup);

  const ApproachEnd end = approach(*setup, ec.controller, driver, judge, truth, options, r);
  record_outcome(r, judge, *setup, end.last);
  // The integrator's grasp program, when the judge saw the moment for it.
  if (judge.grasp_triggered() && !judge.ended()) {
    grasp_and_lift(r, judge, driver, end.command, setup->rest_z, options, ec.controller, truth);
  }
  r.outcome = judge.outcome();
  r.success = judge.success();
  r.standstill = judge.standstill();
  r.time_to_grasp_s = r.success ? judge.time_to_grasp() : kNaN;
  if (physical()) {
    r.time_to_lift_s = judge.time_to_lift();
    r.displacement_before_grasp = judge.max_displacement_before_grasp();
    r.knocked = judge.knocked();
    r.peak_contact_force_before_grasp = judge.peak_contact_force_before_grasp();
    r.grasp_force = judge.holding() ? judge.grasp_force() : kNaN;
    r.lift_height = world.base_p_object().z() - setup->rest_z;
  }
  if (!setup->scene.neighbours.empty()) {
    r.neighbour_displacement =
        detail::largest_neighbour_displacement(setup->scene.neighbours, world.base_T_neighbours());
    r.neighbour_disturbed = r.neighbour_displacement > config.clutter.disturbed_distance;
  }
  r.duration_s = world.time();
  paper_metrics(r, ec, end.policy_ran);
  compute_trace_metrics(end.trace,
                        SynergyNormalization{.max_speed = setup->cc.max_speed,
                                             .max_width_speed = setup->cc.max_width_speed},
                        world.control_period(), driver.command_peaks(), r);
  if (!options.keep_trace) {
    r.ticks.clear();
    r.ticks.shrink_to_fit();
  }
  return r;
}

// The start of episode `index`: its draws, the scene, the arm at its start pose (nullopt when the
// start is out of reach), the controller's settings for this object.
std::optional<EpisodeSetup> EpisodeRunner::Impl::set_up(std::uint64_t index, EpisodeResult& r) {
  EpisodeSetup s;
  s.start = sampler.sample_start(start_stream_seed(config.seed), index);
  r.object = s.start.object.kind;
  r.ball_radius = s.start.ball_radius;
  r.object_width = s.start.object_width;
  r.ring = s.start.ring;
  r.start_distance = s.start.camera_p_goal.norm();
  r.object_size = s.start.size;
  r.size_class = s.start.size_class;
  {
    const ObjectSamplingBins bins = size_bins(sampling);
    r.size_bin = bins.of(s.start.size);
    r.size_bin_min = bins.lower(r.size_bin);
    r.size_bin_max = bins.lower(r.size_bin + 1);
  }
  r.base_p_ball_start = s.start.base_p_ball;

  Rng rng = Rng::for_item(extra_stream_seed(config.seed), index);
  s.base_T_start = s.start.base_T_camera;
  s.scene = draw_scene(s.start, index, rng, s.base_T_start, r);
  // The camera on the cell's bracket, or mounted its stopping distance behind the pads (the
  // adjustable mount, set per object as the generator set it), then the same IK call the
  // generator makes for this start.
  world.set_camera_reach(s.start.camera_reach);
  const sim::IkResult ik = sim::solve_ik(world.kinematics(), world.camera_link(), s.base_T_start,
                                         sim::panda::start_configuration(), {}, &ik_workspace);
  if (!ik.success) return std::nullopt;
  r.grasp_distance = s.start.grasp_distance;
  s.scene.path = trajectory(s.start.base_p_ball, s.scene.table, index, rng);
  if (config.scenario == Scenario::Clutter) {
    // On their own stream: the other draws stay those of the static scenario.
    Rng clutter_rng = Rng::for_item(clutter_stream_seed(config.seed), index);
    Eigen::Isometry3d base_T_object = Eigen::Isometry3d::Identity();
    base_T_object.linear() = s.scene.base_R_object;
    base_T_object.translation() = s.start.base_p_ball;
    s.scene.neighbours =
        detail::draw_neighbours(config.clutter, s.scene, base_T_object, config.friction_min,
                                config.friction_max, clutter_rng);
    r.neighbours = static_cast<int>(s.scene.neighbours.size());
  }
  s.scene.start_q = Eigen::VectorXd(ik.q);
  world.set_scene(s.scene);
  if (config.turn_hand) {
    // The fingers will close along the grasp axis: w_s is the object's width there.
    s.start.object_width = sim::grasp_axis_width(
        s.start.object, s.base_T_start.linear().transpose() * s.scene.base_R_object);
    r.object_width = s.start.object_width;
  }
  s.closing_width =
      s.start.object_width + (physical() && !config.precision ? config.closing_clearance : 0.0);
  if (s.closing_width > sampling.gripper_max_width) {
    char b[320];
    std::snprintf(b, sizeof b,
                  "episode %llu: the %s is %.1f mm wide across the fingers at the hand's yaw, "
                  "more than the hand's %.1f mm opening: expected objects that fit (a lying "
                  "cylinder fits across its axis: evaluate it with --turn-hand)",
                  static_cast<unsigned long long>(index),
                  std::string(sim::shape_name(s.start.object.kind)).c_str(),
                  1000.0 * s.closing_width, 1000.0 * sampling.gripper_max_width);
    throw ConfigError(b);
  }
  s.cc = controller_config(s.closing_width);
  world.set_finger_width(*s.cc.max_width);
  world.reset(ik.q, 0.0);
  world.set_held_orientation(s.base_T_start.linear());
  s.rest_z = world.base_p_object().z();
  return s;
}

// The scene of an episode: the object where the start drew it, the table (tilted when asked, the
// start pose turned to follow its level line when asked), the object's material.
sim::SceneConfig EpisodeRunner::Impl::draw_scene(const expert::DemoStart& start,
                                                 std::uint64_t /*index*/, Rng& rng,
                                                 Eigen::Isometry3d& base_T_start,
                                                 EpisodeResult& r) const {
  sim::SceneConfig scene;
  scene.object = start.object;
  scene.base_R_object = start.base_R_object;
  scene.table = sampling.object.table;
  scene.support.kind = support();
  const double azimuth = rng.uniform(0.0, 360.0);
  if (on_table(config.scenario) && config.tilt_deg > 0.0) {
    // The table leans about the object's contact point, so the object stays where it was drawn
    // (the start pose is still valid).
    scene.table.tilt_deg = config.tilt_deg;
    scene.table.tilt_azimuth_deg = azimuth;
    scene.table.pivot = start.base_p_ball - start.ball_radius * scene.table.normal();
    r.tilt_azimuth_deg = azimuth;
    if (config.align_fingers) {
      base_T_start.linear() = fingers_along_level_line(base_T_start, scene.table);
    }
  }
  // The material, drawn after everything the virtual episodes drew before it existed.
  if (config.mass_model == MassModel::Density) {
    const sim::DensityRange density = sim::typical_density(scene.object.kind);
    scene.material.mass = rng.uniform(density.min, density.max) * scene.object.volume();
  } else {
    scene.material.mass = rng.uniform(config.mass_min, config.mass_max);
  }
  scene.material.friction = rng.uniform(config.friction_min, config.friction_max);
  if (physical()) {
    r.mass = scene.material.mass;
    r.friction = scene.material.friction;
  }
  return scene;
}

EpisodeController EpisodeRunner::Impl::controller_for(const EpisodeSetup& setup,
                                                      std::uint64_t index,
                                                      const EpisodeOptions& options,
                                                      GroundTruth& truth) const {
  EpisodeController ec =
      options.make_policy
          ? EpisodeController{control::Controller(options.make_policy(PolicyRequest{
                                  .index = index,
                                  .input = input,
                                  .truth = &truth,
                                  .ball_radius = setup.start.ball_radius,
                                  .object_width = setup.start.object_width}),
                              setup.cc),
                              nullptr}
          : make_controller(setup.cc, setup.start.ball_radius, setup.start.object_width,
                            setup.start.target, &truth);
  if (sampling.bracket()) {
    // The integrator's target for this object's size class, drawn as the frames are.
    const vision::Circle disc = vision::target_circle(input.size, setup.start.target);
    ec.controller.set_target(
        control::Observation::from_circle(disc.centre, disc.radius, cv::Size(input.size, input.size)));
  }
  return ec;
}

GraspJudge EpisodeRunner::Impl::judge_for(const EpisodeSetup& setup) const {
  return GraspJudge(JudgeSetup{.physical = physical(),
                               .precision = config.precision,
                               .judge_while_tracking = config.scenario == Scenario::Dynamic,
                               .period = world.control_period(),
                               .object_width = setup.closing_width,
                               .position_tolerance =
                                   config.success.position_tolerance(setup.start.ball_radius),
                               .rule = config.success,
                               .program = config.program});
}

// The approach: each tick the camera frame through the observation source, the network thread's
// tick, the judge; then the 1 kHz loop for one period (the arm one physics step per 4 ms).
ApproachEnd EpisodeRunner::Impl::approach(const EpisodeSetup& setup,
                                          control::Controller& controller,
                                          detail::ArmDriver& driver, GraspJudge& judge,
                                          GroundTruth& truth, const EpisodeOptions& options,
                                          EpisodeResult& r) {
  const double period = world.control_period();
  const double grasp_distance = setup.start.grasp_distance;
  const int max_ticks = static_cast<int>(std::ceil(config.approach_time_s() / period - 1e-9));
  const auto after_step = [&] { return physical() && judge.on_step(facts(setup.rest_z)); };
  ApproachEnd end;
  end.trace.reserve(static_cast<std::size_t>(max_ticks) + 1);
  r.ticks.reserve(static_cast<std::size_t>(max_ticks));
  double camera_moved = std::numeric_limits<double>::infinity();
  // A round object in clutter has no grasp axis of its own: turning the hand, the fingers close
  // along the line clearest of the neighbours, chosen once from where they stand at the start.
  std::optional<Eigen::Vector3d> clutter_line;
  // An object whose top view is too near round for the iconic ellipse is not turned for: the
  // generator's rule (expert::turns_for), so that the labels follow what the image shows.
  const bool turns = config.turn_hand && expert::turns_for(world.object(), input.min_elongation);
  if (config.turn_hand && !sim::has_grasp_axis(world.object())) {
    std::vector<Eigen::Vector3d> neighbours;
    for (const Eigen::Isometry3d& t : world.base_T_neighbours()) neighbours.push_back(t.translation());
    clutter_line = sim::clearest_closing_line(world.base_p_object(), neighbours);
  }
  for (int k = 0; k < max_ticks; ++k) {
    const Eigen::Vector3d camera_p_goal =
        world.camera_p_grasp_point() - grasp_distance * Eigen::Vector3d::UnitZ();
    truth.camera_p_goal = camera_p_goal;
    truth.camera_v_ball = world.base_T_camera().linear().transpose() * world.base_v_object();
    if (config.turn_hand) {
      const Eigen::Matrix3d camera_R_base = world.base_T_camera().linear().transpose();
      std::optional<double> angle;
      if (turns) {
        angle =
            sim::grasp_axis_angle(world.object(), camera_R_base * world.base_T_object().linear());
      }
      if (!angle && clutter_line) angle = sim::closing_line_angle(camera_R_base * *clutter_line);
      truth.grasp_axis_angle = angle.value_or(0.0);
    }
    const control::Observation observation = source->observe(world);
    const bool was_converged = controller.converged();
    end.command = controller.tick(observation, period);
    // The policy ran this tick if the controller followed it or latched on its output now.
    if (end.command.status == control::Status::Approaching ||
        (!was_converged && controller.converged())) {
      end.policy_ran = true;
      if (probe) controller.last_input().copyTo(last_input);
    }
    const TickRecord t = record(end.command, observation.has_detection(), grasp_distance,
                                EpisodePhase::Approach);
    end.trace.add(t.time, t.base_p_camera, t.command, t.width, camera_p_goal.norm());
    if (std::isnan(r.time_to_converge_s) && end.command.status == control::Status::Converged) {
      r.time_to_converge_s = t.time;
    }
    const bool over = judge.on_tick(ApproachTick{.time = t.time,
                                                 .status = end.command.status,
                                                 .converged = controller.converged(),
                                                 .position_error = camera_p_goal.norm(),
                                                 .width = end.command.gripper_width,
                                                 .camera_moved = camera_moved});
    r.ticks.push_back(t);
    end.last = t;
    if (options.observer) {
      options.observer->on_tick(TickView{world, controller, end.command, source->last_image(), r});
    }
    if (over) break;
    const Eigen::Vector3d before = world.base_T_camera().translation();
    const detail::ArmDriver::Period p =
        driver.run(end.command, detail::ArmDriver::Fingers::Follow, after_step);
    r.ticks.back().sent_mean = p.mean_velocity;
    camera_moved = (world.base_T_camera().translation() - before).norm();
    if (p.stopped) break;  // the hand pressed on a support
  }
  if (!judge.ended() && !judge.grasp_triggered()) judge.on_timeout();
  return end;
}

// Where the approach ended: the errors and, for the virtual gripper on a table, the fingertips'
// clearance above it.
void EpisodeRunner::Impl::record_outcome(EpisodeResult& r, GraspJudge& judge,
                                         const EpisodeSetup& setup, const TickRecord& last) {
  r.final_error = last.camera_error.norm();
  r.camera_final_error = last.camera_error;
  r.final_width = last.width;
  if (on_table(config.scenario) && !physical()) {
    r.table_clearance = fingertip_table_clearance(config.success, world.base_T_camera(),
                                                  last.base_p_grasp, last.width,
                                                  setup.scene.table);
    judge.apply_table_clearance(r.table_clearance);
  }
}

// The paper's gamma and e_w on the policy's own last output: the network's re-run on the image it
// last saw, or the baseline's recorded output.
void EpisodeRunner::Impl::paper_metrics(EpisodeResult& r, const EpisodeController& ec,
                                        bool policy_ran) {
  if (!policy_ran) return;
  std::array<float, 4> raw{};
  if (probe) {
    raw = probe->predict(view(last_input));
  } else if (ec.recorder != nullptr) {
    raw = ec.recorder->last_output();
  } else {
    return;
  }
  const nn::LabelNormalization normalization = ec.controller.policy().label_normalization();
  const std::array<double, 4> physical_out = normalization.to_physical(raw);
  r.gamma = gamma_metric(Eigen::Vector3d(physical_out[0], physical_out[1], physical_out[2]));
  // The width output is already the normalised opening n = (w - w_s) / (w_max - w_s).
  r.ew = physical_out[3];
  if (probe && model->architecture.yaw_output) {
    r.yaw_rate = normalization.yaw_to_physical(probe->last_outputs()[nn::kYawOutput]);
  }
}

// The program after the trigger (grasp_program.hpp): grasp with force while the servo keeps
// the hand with the object (a converged controller holds still; one tracking a moving object
// keeps tracking), wait for the fingers to stop, lift straight up, hold still. The lift's
// commands go through the same 1 kHz filter as the servo's, numbered after the controller's.
void EpisodeRunner::Impl::grasp_and_lift(EpisodeResult& r, GraspJudge& judge,
                                         detail::ArmDriver& driver, control::Command last,
                                         double rest_z, const EpisodeOptions& options,
                                         control::Controller& controller, GroundTruth& truth) {
  const GraspProgram& program = config.program;
  const double period = world.control_period();
  const auto after_step = [&] { return judge.on_step(facts(rest_z)); };
  std::uint64_t sequence = last.sequence;
  // One tick of the program: `c` through the 1 kHz loop with the fingers left to the grasp.
  auto run = [&](const control::Command& c, EpisodePhase phase, bool observed) {
    // The servo's commands during the grasp come from camera frames; the lift and the hold are
    // the integrator's program.
    const auto origin = phase == EpisodePhase::Grasp ? detail::ArmDriver::Origin::Camera
                                                     : detail::ArmDriver::Origin::Program;
    const detail::ArmDriver::Period p =
        driver.run(c, detail::ArmDriver::Fingers::Leave, after_step, origin);
    if (options.keep_trace || options.observer) {
      TickRecord t = record(c, true, r.grasp_distance, phase);
      t.sent_mean = p.mean_velocity;
      r.ticks.push_back(t);
      if (options.observer) {
        if (!observed) (void)source->observe(world);  // the frame, for the video
        options.observer->on_tick(TickView{world, controller, c, source->last_image(), r});
      }
    }
    return !p.stopped && !judge.ended();
  };

  world.grasp(r.object_width, program.grasp_speed, program.grasp_force);
  const int grasp_ticks = static_cast<int>(std::ceil(program.grasp_timeout_s / period));
  bool stopped = false;
  for (int i = 0; i < grasp_ticks && !stopped; ++i) {
    truth.camera_p_goal = world.camera_p_grasp_point() - r.grasp_distance * Eigen::Vector3d::UnitZ();
    truth.camera_v_ball = world.base_T_camera().linear().transpose() * world.base_v_object();
    const control::Command c = controller.tick(source->observe(world), period);
    sequence = c.sequence;
    if (!run(c, EpisodePhase::Grasp, true)) return;
    stopped = world.gripper().stopped;
  }
  judge.on_grasp_closed(facts(rest_z), stopped);
  if (!judge.holding()) return;

  control::Command stop;
  stop.status = control::Status::Converged;
  stop.reason = "grasp program: hold still";
  control::Command lift = stop;
  lift.status = control::Status::Approaching;
  lift.reason = "grasp program: lift";
  const int lift_ticks =
      static_cast<int>(std::lround(program.lift_height / program.lift_speed / period));
  for (int i = 0; i < lift_ticks; ++i) {
    // Straight up in the base frame, expressed in the camera frame the command speaks.
    lift.camera_linear_velocity =
        world.base_T_camera().linear().transpose() * Eigen::Vector3d(0.0, 0.0, program.lift_speed);
    lift.sequence = ++sequence;
    if (!run(lift, EpisodePhase::Lift, false)) return;
  }
  const int hold_ticks = static_cast<int>(std::lround(program.hold_s / period));
  for (int i = 0; i < hold_ticks; ++i) {
    stop.sequence = ++sequence;
    if (!run(stop, EpisodePhase::Hold, false)) return;
  }
  judge.on_hold_end(facts(rest_z));
}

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
