#pragma once
// What the demonstration generator does, as one plain configuration struct (docs/expert.md).
//
// A demonstration (paper §4.2): a ball of random radius rests at a random place; the camera
// starts on one of several concentric rings around the grasp position ("annual rings of a
// tree", §4.2.1), looking along the approach axis; the scripted expert (expert_field.hpp) drives
// the simulated arm to the grasp pose while every tick records what the camera saw and the label.
//
// Frames and units: positions in the robot's base frame (z up), m; the approach axis and the
// image-down hint are base-frame directions; velocities m/s in the camera (tool) frame; time s.
//
// Labels (what the network learns, paper §4.2.3), each normalised to [0, 1]:
//   vx, vy, vz  from [-velocity_limit, +velocity_limit] m/s, camera frame;
//   width       the normalised opening n itself (action_min 0, action_max 1): 1 = fully open at
//               gripper_max_width, 0 = closed to the object's width w_s = 2 R. A controller maps
//               it back to metres with w_s + n (w_max - w_s). states/command keeps metres.
//
// Threading: plain values.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "seegrasp/expert/expert_field.hpp"
#include "seegrasp/expert/hand_turn.hpp"
#include "seegrasp/sim/object_shape.hpp"
#include "seegrasp/sim/scene.hpp"
#include "seegrasp/sim/world.hpp"
#include "seegrasp/vision/detection_noise.hpp"
#include "seegrasp/vision/iconic.hpp"
#include "seegrasp/vision/target_image.hpp"

namespace seegrasp::expert {

// How the labels are made.
enum class ExpertMode {
  // The label is a function of the relative pose (expert_field.hpp): the same image always gets
  // the same label. The default.
  Consistent,
  // Eq. 2 with a fixed duration from each demonstration's start and Eq. 3 over that duration
  // (PaperLiteralExpert). Kept for comparison: it violates "same image, same label", because two
  // demonstrations pass the same pose at different speeds (tests/expert measures by how much).
  PaperLiteral,
};

// "consistent" | "paper-literal".
std::string_view expert_mode_name(ExpertMode mode);
// Throws ConfigError naming `where` and the allowed names.
ExpertMode parse_expert_mode(std::string_view name, std::string_view where);

// Where demonstrations start, relative to the grasp position (where the camera sits when the ball
// is at the gripper's reach). A start point is
//   grasp position - height * approach_axis + r (cos(theta) u + sin(theta) v)
// with u, v the camera's x and y at the grasp pose (the plane across the approach axis).
// Demonstration i uses ring (i / angles) % radii.size() and angle slot i % angles, so a dataset
// covers every ring and angle evenly; jitter and height are random.
struct StartRingsConfig {
  std::vector<double> radii = {0.03, 0.07, 0.11, 0.15};  // m, ring radii, each >= 0, >= 1 ring
  int angles = 8;                 // angle slots per ring, evenly spaced over 360 deg, >= 1
  double angle_jitter = 1.0;      // fraction of one slot, uniform in +-jitter/2, in [0, 1]
  double radius_jitter = 0.01;    // m, uniform in +-radius_jitter (radius kept >= 0), >= 0
  double height_min = 0.20;       // m, distance back along the approach axis, >= 0
  double height_max = 0.35;       // m, >= height_min
  // Throws ConfigError naming the field.
  void validate() const;
};

// Recovery starts. Ring starts all lie 0.20-0.35 m back and the expert arrives at rest, so a
// closed-loop policy that overshoots a little (a moving ball, a late stop) or drifts sideways near
// the goal sees images no demonstration ever labelled, closer than the grasp distance above all.
// A fraction of demonstrations start near the grasp position instead, some of them past it; their
// labels point back. Offsets are in units of the grasp distance D (so the images agree across
// ball radii, as the labels do): height in [height_min, height_max] * D back along the approach
// axis (negative = past the grasp position, closer to the ball), lateral offset uniform in a disc
// of radius radius_max * D. Whether demonstration i is one depends on (seed, i) only, drawn from a
// stream of its own, so the ring starts' draws do not change with the fraction.
struct RecoveryStartsConfig {
  double fraction = 0.4;     // of all demonstrations, in [0, 1]
  double height_min = -0.4;  // x D, > -0.6 (the camera stays well clear of the ball)
  double height_max = 0.3;   // x D, >= height_min
  double radius_max = 0.2;   // x D, >= 0
  // Throws ConfigError naming the field.
  void validate() const;
};

// The object: a shape drawn from `shapes` per demonstration (sim/object_shape.hpp), of size s
// uniform in [radius_min, radius_max], turned about its upright axis by a uniform yaw, at a
// uniform random position (object_sampling.hpp has the proportions of each shape). Every shape is
// at most 2 s wide across its upright axis, so 2 radius_max bounds the width the hand must span.
struct ObjectSamplingConfig {
  std::vector<sim::ObjectShape::Kind> shapes = {sim::ObjectShape::Kind::Sphere};  // >= 1
  // m, > 0: the sphere's radius, the size every other shape is scaled by. 25-35 mm: the paper's
  // objects are 2.5-4.5 cm, but the Franka Hand opens to 80 mm, which must leave a margin
  // (GeneratorConfig::grasp_margin) on each side of the widest object.
  double radius_min = 0.025;
  double radius_max = 0.035;  // m, >= radius_min
  // Uniform box of object centres (base frame, m). With on_table, only x and y are drawn and the
  // object rests upright on `table` (its centre's height follows from the table and its shape).
  Eigen::Vector3d position_min{0.35, -0.15, 0.0};
  Eigen::Vector3d position_max{0.55, 0.15, 0.0};
  bool on_table = true;
  sim::TableConfig table;  // default: horizontal at z = 0
  // Throws ConfigError naming the field.
  void validate() const;
};

struct GeneratorConfig {
  ExpertMode mode = ExpertMode::Consistent;
  ExpertFieldConfig field;             // the consistent expert (Eq. 2 / Eq. 3 as a field)
  double paper_literal_duration = 2.0;  // s, T of the paper-literal mode, > 0

  StartRingsConfig rings;
  RecoveryStartsConfig recovery;
  ObjectSamplingConfig object;
  // The camera's optical axis during the demonstration (base frame; the ball lies ahead along
  // it at the grasp pose) and the direction that appears as "down" in the image. Up-down grasp:
  // looking straight down, image down = base -y (the Panda's start pose).
  Eigen::Vector3d approach_axis{0.0, 0.0, -1.0};
  Eigen::Vector3d image_down_hint{0.0, -1.0, 0.0};

  // The simulator: physics rate, solver, controller, camera (FOV, and the resolution the ball's
  // mask is rendered at) and the target disc (which fixes the grasp distance).
  // The world's gravity compensation must stay on: without it Bullet's velocity motors lag by a
  // steady ~7e-3 rad/s at the Panda's load, which the expert's proportional tail turns into a
  // standing offset of about 0.5 mm at the goal (demonstrations would end short of the target).
  sim::WorldConfig world;
  // The camera's FOV per demonstration (deg): {0, 0} (the default) = world.camera.fov_deg for
  // every one; otherwise each demonstration draws its FOV uniformly in [min, max] from a stream
  // of its own (seed, index), with its grasp distance, camera mount and images at that FOV, so
  // one model learns several cameras (the robust-training recipe, docs/perception.md). Each in
  // [20, 170], min <= max. The dataset's env_args then carry "fov_range_deg": [min, max].
  std::array<double, 2> fov_range_deg{0.0, 0.0};
  bool fov_drawn() const { return fov_range_deg[0] != 0.0 || fov_range_deg[1] != 0.0; }
  // false (the default): every demonstration's target is world.target, so the grasp distance and
  // the camera mount change with the FOV. true: per-camera targets: world.target is the disc at
  // world.camera.fov_deg, and a demonstration at another FOV gets that camera's image of the
  // object at the same grasp distance (vision::target_for_camera): one mount for every lens, and
  // a target image that tells the network which lens it looks through. Recorded in env_args as
  // "per_camera_target": true; the disc must fit the image at both ends of fov_range_deg.
  bool per_camera_target = false;
  // The target of a demonstration whose camera has `fov_deg` (without a bracket).
  vision::TargetImageConfig target_at(double fov_deg) const;
  // The camera mount (docs/simulation.md, "The camera mount"). 0 (the default): adjustable, set
  // per demonstration to its object's stopping distance, so every object ends between the pads
  // (the paper's adjustable gripper). > 0: one bracket for the whole dataset, the camera this far
  // behind the TCP (m, in (0, 0.3]); each demonstration's target disc is then its size class's:
  // the disc the class's nominal object (the drawn one scaled to the class's middle size) makes
  // with its centre at the TCP (sim::target_at_distance). An object larger than its class's
  // middle stops a little before the pads' centre, a smaller one a little past it. Not with
  // per_camera_target. Recorded in env_args (bracket_reach_m, size_classes).
  double bracket_reach = 0.0;
  // The cell's bracket and size classes (seegrasp demo's, and the ones documented for the default
  // object range): the middle of the 25-35 mm balls' stopping distances at 70 deg (3.16 R: 79-111
  // mm), and four classes of 2.5 mm, so every object stops within 4 mm of the pads' centre (with
  // two classes, 8 mm: an apple's fingertips reached the table in 19 of 200 expert episodes).
  static constexpr double kCellBracket = 0.095;  // m behind the TCP
  static constexpr int kCellSizeClasses = 4;
  // With a bracket: the size range (size_class_range) cut into this many equal classes (>= 1), as
  // an integrator sorts objects by their nominal size.
  int size_classes = 2;
  // m, the classes' range: {0, 0} (the default) = [object.radius_min, object.radius_max]; an
  // evaluation sets a model's own so that its classes stay those it was trained with.
  std::array<double, 2> size_class_range{0.0, 0.0};
  bool bracket() const { return bracket_reach > 0.0; }
  // The class of an object of size `size` (0-based, by object.radius_* bins) and its middle size.
  int size_class(double size) const;
  double class_middle(int size_class) const;
  // A demonstration's target: target_at(fov_deg) without a bracket; with one, the class's disc
  // for `object` (of size `size`) seen with orientation camera_R_object. Throws ConfigError for a
  // disc that does not fit the image.
  vision::TargetImageConfig target_for(const sim::ObjectShape& object, double size,
                                       const Eigen::Matrix3d& camera_R_object,
                                       double fov_deg) const;
  // The recorded images: size and channels (1 gray, 3 RGB with equal channels).
  vision::IconicConfig image{.size = 224, .channels = 3};
  // Detection noise on the recorded images (sim-to-real; vision/detection_noise.hpp), lengths in
  // pixels of the camera (world.camera.resolution); DetectionNoiseConfig::none() for exact
  // geometry. Labels never see it.
  vision::DetectionNoiseConfig noise = vision::DetectionNoiseConfig::training_default();

  double velocity_limit = 0.5;      // m/s per component: the velocity labels' range, >= field.max_speed
  // The expert turns the hand about the optical axis to the object's grasp axis as it approaches
  // (expert/hand_turn.hpp; a box across its narrower side, a lying can across its axis, a round
  // object not at all), the fingers' w_s is the width across that axis, and the dataset records
  // the yaw rate as a fifth label, normalised over +-yaw_rate_limit (rad/s, >= hand_turn's
  // max_rate). Recorded in env_args ("turn_hand", labels.yaw_rate_limit_rad_s).
  bool turn_hand = false;
  HandTurnConfig hand_turn;
  double yaw_rate_limit = 0.8;
  // m, w_max: the Franka Hand's full opening. The widest object plus grasp_margin on each side must
  // fit: 2 object.radius_max + 2 grasp_margin <= gripper_max_width (refused otherwise, never
  // clamped).
  double gripper_max_width = 0.08;
  double grasp_margin = 0.005;  // m, >= 0: free space between an open pad and the widest object

  // End of a demonstration: converged once the remaining displacement to the grasp pose is below
  // goal_tolerance for goal_ticks samples in a row (so every demonstration ends with a few
  // samples at the goal), or after max_ticks samples. Paper-literal: T plus goal_ticks samples.
  double goal_tolerance = 0.0005;  // m, > 0
  int goal_ticks = 5;              // >= 1
  int max_ticks = 300;             // samples, >= goal_ticks

  // Start sampling: the ball's silhouette must lie inside the image with this margin (fraction of
  // the image side) and the inverse kinematics must succeed; otherwise the height, jitter and ball
  // are drawn again, at most max_start_attempts times (then the configuration is refused).
  double start_view_margin = 0.02;  // in [0, 0.25)
  // With the hand in view (world.hand_in_view): the share of the object's silhouette the open
  // fingers must leave visible at the start, in [0, 1]. An operator starts where the camera sees
  // the object; 1 would forbid the outer rings' starts across the fingers' direction.
  double start_visible_min = 0.75;
  int max_start_attempts = 200;     // >= 1

  // Throws ConfigError naming the field (nested fields as "GeneratorConfig.rings.height_max").
  void validate() const;

  // Label normalisation stored with the dataset: [vx, vy, vz] m/s, width fraction (see above).
  std::array<double, 4> action_min() const;
  std::array<double, 4> action_max() const;
};

// The configuration and seed as a JSON object (the dataset's env_args): every field above, plus
// "seed" and "generator" = "seegrasp expert". Deterministic (same input, same bytes).
std::string to_json(const GeneratorConfig& config, std::uint64_t seed);

}  // namespace seegrasp::expert
