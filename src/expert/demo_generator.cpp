#include "seegrasp/expert/demo_generator.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <optional>
#include <sstream>

#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/sim/camera.hpp"
#include "seegrasp/sim/grasp_axis.hpp"
#include "seegrasp/sim/hand_view.hpp"
#include "seegrasp/sim/inverse_kinematics.hpp"
#include "seegrasp/sim/panda.hpp"
#include "seegrasp/expert/object_sampling.hpp"
#include "seegrasp/expert/top_clearance.hpp"
#include "seegrasp/sim/object_renderer.hpp"
#include "seegrasp/vision/circle.hpp"
#include "seegrasp/vision/detection_noise.hpp"
#include "seegrasp/vision/iconic.hpp"
#include "seegrasp/vision/target_image.hpp"

namespace seegrasp::expert {

std::array<double, 7> pose_to_array(const Eigen::Isometry3d& pose) {
  Eigen::Quaterniond q(pose.linear());
  q.normalize();
  // q and -q are the same rotation: one sign keeps the stored numbers continuous and comparable.
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d t = pose.translation();
  return {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()};
}

namespace {

sim::World make_world(const GeneratorConfig& config, const sim::RobotDescription& robot) {
  config.validate();
  return sim::World(robot, config.world, sim::SceneConfig{.table = config.object.table});
}

template <std::size_t N>
void append(std::vector<double>& out, const std::array<double, N>& values) {
  out.insert(out.end(), values.begin(), values.end());
}

void append(std::vector<double>& out, const Eigen::Vector3d& v) {
  out.insert(out.end(), {v.x(), v.y(), v.z()});
}

}  // namespace

struct DemoGenerator::Impl {
  GeneratorConfig config;
  sim::World world;
  Eigen::Matrix3d base_R_camera;    // the whole demonstration
  cv::Mat target;                   // the fixed target image
  cv::Mat camera_target;            // scratch: a per-camera target (GeneratorConfig::target_at)
  cv::Mat mask;                     // scratch: the rendered ball mask
  vision::DetectionNoise noise;     // its latency line is emptied per demonstration
  sim::KinematicState ik_workspace;
  Eigen::VectorXd ik_seed = sim::panda::start_configuration();

  Impl(const GeneratorConfig& c, const sim::RobotDescription& robot)
      : config(c),
        world(make_world(c, robot)),
        base_R_camera(sim::camera_rotation_looking_along(c.approach_axis, c.image_down_hint)),
        noise(c.noise),
        ik_workspace(world.kinematics().make_state()) {
    vision::render_target_image(config.image, config.world.target, target);
    // The dataset's layout stores the Panda's 7 joints (and IK starts from its start pose).
    if (world.kinematics().dof() != static_cast<int>(dataset::kJointDim)) {
      throw ConfigError("DemoGenerator: the robot has " + std::to_string(world.kinematics().dof()) +
                        " joints on the camera's chain, expected " +
                        std::to_string(dataset::kJointDim) + " (the dataset layout's Panda)");
    }
  }

  dataset::ImageFormat format() const {
    return {config.image.size, config.image.size, config.image.channels};
  }

  // Whether demonstration `index` starts near the goal: one draw from a stream of its own.
  bool is_recovery(std::uint64_t seed, std::uint64_t index) const {
    if (config.recovery.fraction <= 0.0) return false;
    std::uint64_t mix = seed ^ 0x7265636f76657279ULL;  // "recovery"
    return Rng::for_item(splitmix64(mix), index).uniform() < config.recovery.fraction;
  }

  // Which shape demonstration `index` uses: one draw from a stream of its own (so a sphere-only
  // configuration draws exactly what it drew before shapes existed).
  sim::ObjectShape::Kind shape_kind(std::uint64_t seed, std::uint64_t index) const {
    const auto& shapes = config.object.shapes;
    if (shapes.size() == 1) return shapes[0];
    std::uint64_t mix = seed ^ 0x6f626a6563742d6bULL;  // "object-k"
    const double u = Rng::for_item(splitmix64(mix), index).uniform();
    const auto k = std::min(shapes.size() - 1, static_cast<std::size_t>(u * shapes.size()));
    return shapes[k];
  }

  // The camera of demonstration `index`: world.camera() or, with a FOV range, its FOV drawn from
  // a stream of its own (so a fixed-FOV configuration draws exactly what it drew before).
  sim::PinholeCamera camera_for(std::uint64_t seed, std::uint64_t index) const {
    if (!config.fov_drawn()) return world.camera();
    std::uint64_t mix = seed ^ 0x666f762d64726177ULL;  // "fov-draw"
    const double u = Rng::for_item(splitmix64(mix), index).uniform();
    sim::CameraConfig c = config.world.camera;
    c.fov_deg = config.fov_range_deg[0] + u * (config.fov_range_deg[1] - config.fov_range_deg[0]);
    return sim::PinholeCamera(c);
  }

  // The ball and the camera's start pose; draws from `rng` in a fixed order per attempt, until
  // the object is in view and the pose reachable.
  std::pair<DemoStart, sim::JointVector> sample_start(Rng& rng, std::uint64_t index, bool recovery,
                                                      sim::ObjectShape::Kind kind,
                                                      const sim::PinholeCamera& camera) {
    for (int attempt = 1; attempt <= config.max_start_attempts; ++attempt) {
      Eigen::Isometry3d camera_T_object;
      DemoStart s =
          draw_start(rng, index, recovery, kind, camera.config().fov_deg, camera_T_object);
      s.attempts = attempt;
      if (!in_view(camera, s.object, camera_T_object)) continue;
      // The camera on its bracket, or mounted its stopping distance behind the pads.
      world.set_camera_reach(s.camera_reach);
      if (config.world.hand_in_view && hidden_at_start(camera, s, camera_T_object)) continue;
      const sim::IkResult ik = sim::solve_ik(world.kinematics(), world.camera_link(),
                                             s.base_T_camera, ik_seed, {}, &ik_workspace);
      if (!ik.success) continue;
      return {s, ik.q};
    }
    throw no_start(index, recovery);
  }

  // Demonstration `index`'s ring (its slot on the ring: index % angles).
  int ring_of(std::uint64_t index) const {
    const auto n_rings = static_cast<std::uint64_t>(config.rings.radii.size());
    const auto n_angles = static_cast<std::uint64_t>(config.rings.angles);
    return static_cast<int>((index / n_angles) % n_rings);
  }

  // One attempt's draws: the object, its grasp geometry, the start's offset from the goal and
  // the camera there; `camera_T_object` is the object seen from that start.
  DemoStart draw_start(Rng& rng, std::uint64_t index, bool recovery, sim::ObjectShape::Kind kind,
                       double fov_deg, Eigen::Isometry3d& camera_T_object) {
    DemoStart s;
    s.ring = recovery ? -1 : ring_of(index);
    s.recovery = recovery;
    const double size = draw_object(rng, kind, s);
    s.size = size;
    const Eigen::Matrix3d camera_R_object = base_R_camera.transpose() * s.base_R_object;
    const vision::TargetImageConfig target =
        config.target_for(s.object, size, camera_R_object, fov_deg);
    const double d = sim::object_grasp_distance(s.object, camera_R_object, fov_deg, target);
    s.grasp_distance = d;
    s.target = target;
    s.size_class = config.bracket() ? config.size_class(size) : -1;
    s.camera_reach = config.bracket() ? config.bracket_reach : d;
    s.fov_deg = fov_deg;
    s.ball_radius =
        kind == sim::ObjectShape::Kind::Sphere ? size : equivalent_radius(d, fov_deg, target);
    // The fingers close along the camera's y axis, or once the hand has turned, along the
    // object's grasp axis.
    s.object_width =
        turns(s.object)
            ? sim::grasp_axis_width(s.object, camera_R_object)
            : 2.0 * s.object.support(camera_R_object.transpose() * Eigen::Vector3d::UnitY());
    draw_offset(rng, index, s);
    camera_T_object = Eigen::Isometry3d::Identity();
    camera_T_object.linear() = camera_R_object;
    camera_T_object.translation() = place_camera(s);
    return s;
  }

  // The object's size, position and turn about the vertical; returns the size drawn.
  double draw_object(Rng& rng, sim::ObjectShape::Kind kind, DemoStart& s) const {
    const ObjectSamplingConfig& ball = config.object;
    const double size = rng.uniform(ball.radius_min, ball.radius_max);
    const double x = rng.uniform(ball.position_min.x(), ball.position_max.x());
    const double y = rng.uniform(ball.position_min.y(), ball.position_max.y());
    const double z = rng.uniform(ball.position_min.z(), ball.position_max.z());
    s.object = draw_shape(kind, size, rng);
    const double yaw =
        kind == sim::ObjectShape::Kind::Sphere ? 0.0 : rng.uniform(0.0, 2.0 * std::numbers::pi);
    const sim::TableConfig upright =
        ball.on_table ? ball.table : sim::TableConfig{};  // in the air: standing up along z
    s.base_R_object = rest_orientation(kind, upright, yaw);
    // Resting on the table: the centre its lowest point's depth above the surface.
    const double rest = s.object.support(s.base_R_object.transpose() * -upright.normal());
    s.base_p_ball =
        ball.on_table ? ball.table.ball_resting_at(x, y, rest) : Eigen::Vector3d(x, y, z);
    return size;
  }

  // Where the start sits around the goal: on the ring's slot, or anywhere near the goal for a
  // recovery start.
  void draw_offset(Rng& rng, std::uint64_t index, DemoStart& s) const {
    const double d = s.grasp_distance;
    if (s.recovery) {
      // Uniform in the disc of radius radius_max * D, and in the height interval.
      const RecoveryStartsConfig& r = config.recovery;
      s.ring_radius = r.radius_max * d * std::sqrt(rng.uniform());
      s.angle = 2.0 * std::numbers::pi * rng.uniform();
      s.height = d * rng.uniform(r.height_min, r.height_max);
      return;
    }
    const StartRingsConfig& rings = config.rings;
    const auto n_angles = static_cast<std::uint64_t>(rings.angles);
    const double slot = static_cast<double>(index % n_angles);
    s.ring_radius =
        std::max(0.0, rings.radii[s.ring] + rng.uniform(-rings.radius_jitter, rings.radius_jitter));
    s.angle = 2.0 * std::numbers::pi * (slot + rings.angle_jitter * rng.uniform(-0.5, 0.5)) /
              static_cast<double>(n_angles);
    s.height = rng.uniform(rings.height_min, rings.height_max);
  }

  // The start camera from the goal and the drawn offset; returns camera_p_ball there.
  Eigen::Vector3d place_camera(DemoStart& s) const {
    const double d = s.grasp_distance;
    const Eigen::Vector3d u = base_R_camera.col(0), v = base_R_camera.col(1);
    const Eigen::Vector3d axis = base_R_camera.col(2);
    const Eigen::Vector3d base_p_grasp = s.base_p_ball + s.base_R_object * sim::grasp_point(s.object);
    const Eigen::Vector3d base_p_goal = base_p_grasp - d * axis;
    const Eigen::Vector3d start = base_p_goal - s.height * axis +
                                  s.ring_radius * (std::cos(s.angle) * u + std::sin(s.angle) * v);
    s.base_T_camera.linear() = base_R_camera;
    s.base_T_camera.translation() = start;
    const Eigen::Vector3d camera_p_ball = s.base_T_camera.inverse() * s.base_p_ball;
    s.camera_p_goal = s.base_T_camera.inverse() * base_p_grasp - d * Eigen::Vector3d::UnitZ();
    return camera_p_ball;
  }

  // The whole silhouette in view (with the margin) at the start; after that the straight
  // approach only brings the object closer to the image centre.
  bool in_view(const sim::PinholeCamera& camera, const sim::ObjectShape& object,
               const Eigen::Isometry3d& camera_T_object) const {
    const double side = camera.resolution();
    const double margin = config.start_view_margin * side;
    const sim::ObjectSilhouette p = sim::project_object(camera, object, camera_T_object);
    if (!p.bounded) return false;
    const double lo = -0.5 + margin, hi = side - 0.5 - margin;
    return !(p.bounds.x < lo || p.bounds.y < lo || p.bounds.x + p.bounds.width > hi ||
             p.bounds.y + p.bounds.height > hi);
  }

  // Whether the open fingers hide more of the object at the start than start_visible_min allows
  // (the hand in view): a cell's operator starts where the camera sees the object. The fingers stand rigidly on the camera's mount, so their boxes in the camera frame come from the
  // world at any pose once the mount and the opening are set.
  bool hidden_at_start(const sim::PinholeCamera& camera, const DemoStart& s,
                       const Eigen::Isometry3d& camera_T_object) {
    world.set_finger_width(config.gripper_max_width);
    const Eigen::Isometry3d start_T_now = s.base_T_camera * world.base_T_camera().inverse();
    std::vector<sim::VisibleBody> fingers = world.visible_hand();
    for (sim::VisibleBody& b : fingers) b.base_T_body = start_T_now * b.base_T_body;
    sim::render_object_mask(camera, s.object, camera_T_object, mask);
    const double whole = cv::sum(mask)[0];
    sim::occlude_mask(camera, s.base_T_camera,
                      sim::visible_body(s.object, s.base_T_camera * camera_T_object), fingers,
                      mask);
    return cv::sum(mask)[0] < config.start_visible_min * whole;
  }

  Error no_start(std::uint64_t index, bool recovery) const {
    std::ostringstream out;
    if (recovery) {
      out << "demonstration " << index << ": no recovery start had the ball in view and the pose "
          << "reachable in " << config.max_start_attempts
          << " draws: narrow GeneratorConfig.recovery.radius_max or raise recovery.height_min";
      return Error(out.str());
    }
    const int ring = ring_of(index);
    out << "demonstration " << index << ": no start point on ring " << ring << " (radius "
        << config.rings.radii[ring] << " m) had the ball in view and the pose reachable in "
        << config.max_start_attempts
        << " draws: widen GeneratorConfig.rings.height_min/height_max, shrink the ring radii or "
           "move GeneratorConfig.object.position_min/max toward the robot";
    return Error(out.str());
  }

  // The expert's command at the goal offset `camera_p_goal` and time t (paper-literal: by time
  // alone).
  struct Expert {
    const GeneratorConfig& config;
    std::optional<PaperLiteralExpert> paper;
    double radius;
    TopPass top;
    ExpertCommand operator()(const Eigen::Vector3d& camera_p_goal, double t) const {
      return paper ? paper->command(t) : expert_command(config.field, camera_p_goal, radius, top);
    }
  };

  DemoResult generate(std::uint64_t seed, std::uint64_t index) {
    Rng rng = Rng::for_item(seed, index);
    const sim::PinholeCamera camera = camera_for(seed, index);
    auto [start, q0] =
        sample_start(rng, index, is_recovery(seed, index), shape_kind(seed, index), camera);
    DemoResult result;
    result.start = start;
    // The expert's field scales with the object's (equivalent) radius; the width label's zero is
    // the object's width across the fingers.
    const bool literal = config.mode == ExpertMode::PaperLiteral;
    // A full-width top is passed open and centred (top_clearance.hpp).
    const TopClearance clearance =
        top_clearance(start.object, start.object_width, start.object_width,
                      config.gripper_max_width, config.grasp_margin);
    const Expert expert{config,
                        literal ? std::optional<PaperLiteralExpert>(PaperLiteralExpert(
                                      start.camera_p_goal, config.paper_literal_duration))
                                : std::nullopt,
                        start.ball_radius, clearance.pass};
    reset_world(start, q0, expert);
    begin_demo(start, result.demo);
    const int literal_ticks =
        static_cast<int>(std::ceil(config.paper_literal_duration / world.control_period() - 1e-9));
    int at_goal = 0;
    for (int k = 0; k < config.max_ticks; ++k) {
      const Eigen::Isometry3d camera_T_object = world.camera_T_object();
      const Eigen::Vector3d camera_p_goal = camera_T_object * sim::grasp_point(start.object) -
                                            start.grasp_distance * Eigen::Vector3d::UnitZ();
      record_image(k, camera, start, camera_T_object, rng, result);
      const double t = world.time();
      ExpertCommand command = clip_label(expert(camera_p_goal, t), result);
      const double yaw_rate = turn(command, start, camera_T_object, camera_p_goal);
      clear_top(command, camera_p_goal, clearance);
      const double n = std::clamp(command.width_fraction, 0.0, 1.0);
      const double width = start.object_width + n * (config.gripper_max_width - start.object_width);
      record_sample(command, n, width, t, result.demo);
      if (config.turn_hand) {
        const double label = (yaw_rate + config.yaw_rate_limit) / (2.0 * config.yaw_rate_limit);
        result.demo.yaw_actions.push_back(static_cast<float>(std::clamp(label, 0.0, 1.0)));
      }
      result.final_error = camera_p_goal.norm();
      // The end: the goal held for goal_ticks samples (consistent), or the fixed duration plus
      // goal_ticks samples (paper-literal).
      at_goal = camera_p_goal.norm() < config.goal_tolerance ? at_goal + 1 : 0;
      if (literal ? k + 1 >= literal_ticks + config.goal_ticks : at_goal >= config.goal_ticks) {
        result.converged = true;
        break;
      }
      // 4. Act.
      world.set_finger_width(width);
      world.step(command.velocity, yaw_rate);
    }
    return result;
  }

  // Whether the expert turns the hand for `object` (hand_turn.hpp's rule on the ellipse's
  // threshold).
  bool turns(const sim::ObjectShape& object) const {
    return config.turn_hand && turns_for(object, config.image.min_elongation);
  }

  // With turn_hand: the turning expert's command (expert/hand_turn.hpp) from the grasp axis the
  // image shows now, and its yaw rate; 0 and the command as it was otherwise.
  double turn(ExpertCommand& command, const DemoStart& start,
              const Eigen::Isometry3d& camera_T_object, const Eigen::Vector3d& camera_p_goal) const {
    if (!turns(start.object)) return 0.0;
    const double angle =
        sim::grasp_axis_angle(start.object, camera_T_object.linear()).value_or(0.0);
    return apply_hand_turn(command, angle, camera_p_goal, config.hand_turn);
  }

  // The scene of the start, the arm at q0 and the fingers where the expert's first command puts
  // them: a state the label agrees with.
  void reset_world(const DemoStart& start, const sim::JointVector& q0, const Expert& expert) {
    sim::SceneConfig scene;
    scene.table = config.object.table;
    scene.object = start.object;
    scene.base_R_object = start.base_R_object;
    scene.path = sim::ObjectPath::fixed(start.base_p_ball);
    scene.start_q = q0;
    world.set_scene(scene);
    const double object_width = start.object_width;  // w_s
    const double open_width = config.gripper_max_width;
    ExpertCommand first = expert(start.camera_p_goal, 0.0);
    if (config.turn_hand) {
      Eigen::Isometry3d camera_T_object = Eigen::Isometry3d::Identity();
      camera_T_object.linear() = base_R_camera.transpose() * start.base_R_object;
      turn(first, start, camera_T_object, start.camera_p_goal);
    }
    world.set_finger_width(object_width +
                           std::clamp(first.width_fraction, 0.0, 1.0) * (open_width - object_width));
    world.reset(q0, 0.0);
    noise.reset();
    // Hold the exact start orientation, not the one IK reached to within its tolerance.
    world.set_held_orientation(base_R_camera);
  }

  void begin_demo(const DemoStart& start, dataset::Demo& demo) {
    const std::size_t bytes = format().bytes();
    demo.ball_radius = start.ball_radius;
    if (config.per_camera_target || config.bracket()) {
      vision::render_target_image(config.image, start.target, camera_target);
      demo.target_image.assign(camera_target.data, camera_target.data + bytes);
    } else {
      demo.target_image.assign(target.data, target.data + bytes);
    }
    const std::size_t expected = 64;  // typical length: avoids most regrowth
    demo.current_images.reserve(expected * bytes);
    demo.actions.reserve(expected * dataset::kActionDim);
    if (config.turn_hand) demo.yaw_actions.reserve(expected);
  }

  // 1. Sample k's image, rendered straight into the demonstration's buffer: the exact
  // silhouette's circle, then what a detector would have reported of it.
  void record_image(int k, const sim::PinholeCamera& camera, const DemoStart& start,
                    const Eigen::Isometry3d& camera_T_object, Rng& rng, DemoResult& result) {
    const dataset::ImageFormat image = format();
    const std::size_t bytes = image.bytes();
    dataset::Demo& demo = result.demo;
    demo.current_images.resize((static_cast<std::size_t>(k) + 1) * bytes);
    cv::Mat out(image.height, image.width, CV_MAKETYPE(CV_8U, image.channels),
                demo.current_images.data() + static_cast<std::size_t>(k) * bytes);
    sim::render_object_mask(camera, start.object, camera_T_object, mask);
    if (config.world.hand_in_view) {
      // What the fingers hide, as the cell's camera would see it (hand_view.hpp).
      sim::occlude_mask(camera, world.base_T_camera(),
                        sim::visible_body(start.object, world.base_T_object()),
                        world.visible_hand(), mask);
    }
    vision::AppliedNoise applied;
    const std::optional<vision::Circle> seen = noise.apply(
        vision::circle_from_mask(mask, vision::MaskEncoding::Coverage), mask.size(), rng, &applied);
    const vision::Detection detection =
        vision::render_iconic_from_detection(seen, mask.size(), config.image, out);
    if (applied.jitter || applied.occlusion || applied.box || applied.dropout ||
        applied.false_detection) {
      ++result.noisy_frames;
    }
    if (!detection.detected()) ++result.undetected_frames;
  }

  // 2. The label from the ground truth, each velocity component cut to the limit.
  ExpertCommand clip_label(ExpertCommand command, DemoResult& result) const {
    const double limit = config.velocity_limit;
    for (int i = 0; i < 3; ++i) {
      if (std::abs(command.velocity[i]) > limit) {
        command.velocity[i] = std::clamp(command.velocity[i], -limit, limit);
        ++result.clipped_labels;
      }
    }
    return command;
  }

  // 3. The sample: the normalised label (opening n), the states and the command with its width.
  void record_sample(const ExpertCommand& command, double n, double width, double t,
                     dataset::Demo& demo) const {
    const double limit = config.velocity_limit;
    for (int i = 0; i < 3; ++i) {
      const float label = static_cast<float>((command.velocity[i] + limit) / (2.0 * limit));
      demo.actions.push_back(std::clamp(label, 0.0f, 1.0f));
    }
    demo.actions.push_back(static_cast<float>(n));
    dataset::DemoStates& s = demo.states;
    const sim::JointVector q = world.q();
    s.joint_positions.insert(s.joint_positions.end(), q.data(), q.data() + q.size());
    append(s.tcp_pose, pose_to_array(world.base_T_tcp()));
    append(s.camera_pose, pose_to_array(world.base_T_camera()));
    append(s.ball_position, world.base_p_object());
    append(s.command, std::array<double, 4>{command.velocity.x(), command.velocity.y(),
                                            command.velocity.z(), width});
    s.time.push_back(t);
    ++demo.num_samples;
  }
};

DemoGenerator::DemoGenerator(const GeneratorConfig& config, const sim::RobotDescription& robot)
    : impl_(std::make_unique<Impl>(config, robot)) {}

DemoGenerator::DemoGenerator(const GeneratorConfig& config)
    : DemoGenerator(config, sim::panda::load()) {}

DemoGenerator::~DemoGenerator() = default;
DemoGenerator::DemoGenerator(DemoGenerator&&) noexcept = default;
DemoGenerator& DemoGenerator::operator=(DemoGenerator&&) noexcept = default;

DemoResult DemoGenerator::generate(std::uint64_t seed, std::uint64_t index) {
  return impl_->generate(seed, index);
}

DemoStart DemoGenerator::sample_start(std::uint64_t seed, std::uint64_t index) {
  Rng rng = Rng::for_item(seed, index);
  return impl_->sample_start(rng, index, impl_->is_recovery(seed, index),
                             impl_->shape_kind(seed, index), impl_->camera_for(seed, index))
      .first;
}

const GeneratorConfig& DemoGenerator::config() const { return impl_->config; }
dataset::ImageFormat DemoGenerator::image_format() const { return impl_->format(); }
const cv::Mat& DemoGenerator::target_image() const { return impl_->target; }
const sim::World& DemoGenerator::world() const { return impl_->world; }

}  // namespace seegrasp::expert
