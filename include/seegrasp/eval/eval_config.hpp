#pragma once
// What one closed-loop evaluation runs (docs/evaluation.md): the scenario of paper §5, the
// controller (the learned policy or a baseline), the randomisation and the success rule.
//
//   eval::EvalConfig config;                       // defaults: static scenario, expert, 20 episodes
//   config.controller = eval::ControllerKind::Policy;
//   config.model = "runs/quick/model.safetensors";
//   config.validate();
//   eval::Evaluation result = eval::evaluate(config);   // evaluation.hpp
//
// Start poses and balls come from the demonstration generator's own sampler (expert::
// DemoGenerator::sample_start: rings around the grasp position, random ball radius and place)
// on a stream derived from `seed` that never coincides with `seegrasp generate --seed` (held-out
// starts even when the numbers are equal).
//
// Frames and units: base frame (z up), m, m/s, s, degrees where the name says _deg.
// Threading: plain values.
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "seegrasp/control/controller_config.hpp"
#include "seegrasp/eval/grasp_program.hpp"
#include "seegrasp/eval/ibvs_policy.hpp"
#include "seegrasp/eval/perception.hpp"
#include "seegrasp/eval/sequential_policy.hpp"
#include "seegrasp/eval/success_criteria.hpp"
#include "seegrasp/expert/generator_config.hpp"
#include "seegrasp/nn/model_setup.hpp"

namespace seegrasp::eval {

// Paper §5's experiments.
enum class Scenario {
  StaticTable,  // "static": up-down grasp of a ball resting on the table (§5.2.1)
  Side,         // "side": the camera looks horizontally at a ball held in the air (§5.2.2)
  Dynamic,      // "dynamic": the ball moves on the table on a line or circle (§5.3)
  Clutter,      // "clutter": static, with rigid neighbours on the table around it (ClutterConfig)
};

enum class ControllerKind {
  Policy,      // the trained network, control::Controller::load(model)
  Expert,      // the scripted expert's field on ground truth (expert_policy.hpp): an upper bound
  Sequential,  // the expert's arm motion with the gripper open until Converged, then closing
  Ibvs,        // classic IBVS on the disc's centre and radius (ibvs_policy.hpp), then closing
};

// How the ball moves in the dynamic scenario.
enum class Motion {
  Line,    // straight across the table at target_speed, direction drawn per episode
  Circle,  // a circle of circle_radius on the table at target_speed, phase drawn per episode
  Mixed,   // even episodes line, odd episodes circle
};

// How an episode's object mass is drawn (physical gripper).
enum class MassModel {
  Uniform,  // "uniform": a mass in [mass_min, mass_max], independent of the object's size
  Density,  // "density": sim::typical_density(shape) x the object's volume
};

// The clutter scenario's neighbours (sim::Neighbour): rigid bodies on the table around the object
// that the fingers can hit and push, with the physical gripper. Each is a ball, an upright can or
// a carton (drawn evenly), its size drawn per episode, its mass from sim::typical_density x its
// volume, its friction from EvalConfig's range; placed at a random bearing, its centre
// [distance_min, distance_max] from the object's along the table, with at least `gap_min` between
// its footprint's circle and the object's and every other neighbour's (a neighbour that finds no
// clear place in 64 tries is left out; EpisodeResult::neighbours counts those placed).
struct ClutterConfig {
  int neighbours_min = 2, neighbours_max = 4;        // in [0, 8]
  double distance_min = 0.06, distance_max = 0.12;   // m, centre to centre, > 0
  double gap_min = 0.01;                             // m, >= 0
  double size_min = 0.02, size_max = 0.035;          // m: radius (ball, can), half side (carton)
  double can_height_min = 0.05, can_height_max = 0.11;  // m
  double carton_half_height_min = 0.015, carton_half_height_max = 0.04;  // m
  // m, > 0: a neighbour whose centre ends farther than this from its start was disturbed.
  double disturbed_distance = 0.01;
  // Throws ConfigError naming `where`.field.
  void validate(const char* where) const;
};

// Names as on the command line: "static" | "side" | "dynamic" | "clutter", "policy" | ...
std::string_view scenario_name(Scenario scenario);
std::string_view controller_name(ControllerKind kind);
std::string_view motion_name(Motion motion);
std::string_view mass_model_name(MassModel model);
// Throw ConfigError naming `where` (e.g. "--scenario") and the allowed names.
Scenario parse_scenario(std::string_view name, std::string_view where);
ControllerKind parse_controller(std::string_view name, std::string_view where);
Motion parse_motion(std::string_view name, std::string_view where);
MassModel parse_mass_model(std::string_view name, std::string_view where);

// s: EvalConfig::latency_s's default, camera exposure to command (see there).
inline constexpr double kDefaultLatency = 0.06;

struct EvalConfig {
  Scenario scenario = Scenario::StaticTable;
  ControllerKind controller = ControllerKind::Expert;
  // Model file (seegrasp train's model.safetensors); required for `policy`, unused otherwise.
  std::filesystem::path model;

  int episodes = 20;       // >= 1
  std::uint64_t seed = 1;  // the evaluation stream (held out from `generate --seed`, see above)

  // Camera FOV, deg, in (0, 180), or 0 (the default): the FOV the policy's model was trained
  // with (the middle of its range if it was drawn from one), 70 for the baselines. Sets the grasp
  // distance (paper §5.4); evaluating a model at another FOV is the paper's FOV experiment.
  double fov_deg = 0.0;
  // Object plane tilt (paper §5.6), deg in [0, 80): the table under the ball leans by this much
  // toward an azimuth drawn per episode; the camera keeps its up-down approach, so the ball's
  // image is unchanged and the success rule's finger-table clearance decides (docs/evaluation.md).
  // Only for the table scenarios (static, dynamic).
  double tilt_deg = 0.0;
  // On a tilted table, turn the hand about its approach axis at the start so the fingers close
  // along the slope's level line (both fingertips at one height), as a grasp planner on a slope
  // would. The policy is unaffected in principle: its input is a disc and its output is in the
  // camera frame, so a turn about the optical axis turns both. Off: the Panda's fixed hand yaw,
  // so on a random azimuth the fingers often close up and down the slope.
  bool align_fingers = false;
  // The expert turns the hand about its optical axis while it approaches, so that the fingers
  // close along the object's grasp axis (a box across its narrower side; a round object in
  // clutter along the line clearest of its neighbours, chosen at the start; sim/grasp_axis.hpp), at
  // a yaw rate read from the grasp axis's angle in the image; each object's w_s is then its width
  // across that axis. The expert, or a policy whose model has a yaw output (for one, the runner
  // turns it on by itself: the network turns the hand whatever the option says, and each
  // object's w_s must be the one it closes on). Off: the hand keeps its yaw.
  bool turn_hand = false;
  // The expert and sequential baselines add the ball's velocity to the field's command (a
  // feed-forward, expert/expert_label.hpp): the expert DAgger labels moving states with. Off:
  // the field alone, the expert the generator's demonstrations show.
  bool expert_feed_forward = false;
  // The expert field's funnel (ExpertFieldConfig::funnel_slope) for the expert and sequential
  // baselines (and DAgger's labels), >= 0; the generator's by default, 0 = the straight approach
  // of datasets made before the funnel.
  double funnel_slope = expert::ExpertFieldConfig{}.funnel_slope;
  double target_speed = 0.03;  // m/s, >= 0: the ball's speed in the dynamic scenario
  Motion motion = Motion::Mixed;
  double circle_radius = 0.05;  // m, > 0: radius of the circular motion
  ClutterConfig clutter{};      // the clutter scenario's neighbours
  // The objects: shapes drawn per episode (one: every episode; several: a mix, reported per
  // shape), of size (the sphere's radius) in [ball_radius_min, ball_radius_max].
  std::vector<sim::ObjectShape::Kind> objects = {sim::ObjectShape::Kind::Sphere};
  double ball_radius_min = 0.025;  // m, > 0
  double ball_radius_max = 0.035;  // m, >= ball_radius_min; the widest object must fit the hand
  // The camera mount (expert::GeneratorConfig::bracket_reach). Unset (the default): the policy's
  // model's (its setup's bracket and size classes; a model without one: per object), per object
  // for the baselines. 0: set per object to its stopping distance. > 0: one bracket this far
  // behind the TCP (m) for every episode, size_classes classes over size_class_range, and the
  // controller given its object's class's target (Controller::set_target: the class's nominal
  // object at the TCP, what an integrator who knows the class can draw). resolve_model_cell puts
  // the mount in use here. Success is reported per size bin either way.
  std::optional<double> bracket_reach{};
  int size_classes = 2;  // >= 1
  // m: {0, 0} = [ball_radius_min, ball_radius_max]; a bracket model's own range when it is its
  // mount that is used.
  std::array<double, 2> size_class_range{0.0, 0.0};
  // The fingers in the camera's view (sim::WorldConfig::hand_in_view): drawn by the colour
  // camera, taken out of the exact silhouette where they hide the object.
  bool hand_in_view = false;

  // Physical (the default): the Franka Hand's fingers in Bullet, the object a rigid body, an
  // episode ending in a grasp, a lift and a hold (grasp_program.hpp). Virtual: the paper's
  // geometric success at convergence (success_criteria.hpp), kept to compare with it.
  sim::WorldConfig::Gripper gripper = sim::WorldConfig::Gripper::Physical;
  GraspProgram program;
  // The object's material, drawn per episode (physical only): kg and friction coefficient.
  // Uniform (the default, the figures so far): a mass in [mass_min, mass_max] whatever the size.
  // Density: a density in sim::typical_density(shape) times the object's volume.
  MassModel mass_model = MassModel::Uniform;
  double mass_min = 0.05, mass_max = 0.4;
  double friction_min = 0.5, friction_max = 1.0;
  // The baselines' gripper (controller_policies.hpp). Sequential: pre-shaped to the object's width
  // plus preshape_margin during the approach, closing after it stops (what a practitioner does),
  // or `sequential_open`: fully open until it stops (paper Fig. 11's "traditional method"). IBVS:
  // pre-shaped, closing once its feature error is inside IbvsConfig::close_tolerance (it can grasp
  // a moving object on the fly), or `ibvs_close_on_converge`: open, closing once it stops.
  double preshape_margin = 0.01;  // m, >= 0: on the width, so 5 mm per side
  // m, >= 0, physical gripper: what the integrator adds to the object's width for the controller's
  // w_s (ControllerConfig::object_width), so fingers closing during the approach stop this much
  // wider than the object (half on each side) and grasp() squeezes the rest. Closing to the
  // object's exact width while still moving pushes it whenever the hand is a millimetre off.
  double closing_clearance = 0.004;
  bool sequential_open = false;
  bool ibvs_close_on_converge = false;
  // Sequential's closing trigger: unset (the default), when the Controller converges (the arm has
  // stopped); set, on a steady image (ImageCloseTrigger, sequential_policy.hpp): the hand closes
  // while the arm still moves. Chosen per scenario by tools/tune_baselines.py on development
  // seeds (docs/evaluation.md, "Tuned baselines"). The other controllers ignore it.
  std::optional<ImageCloseTrigger> sequential_trigger{};

  // Paper §5.5's precision protocol: stop_speed 0 (never latch Converged), run until the arm
  // stands still (or max_time_s), then report gamma and e_w at the end.
  bool precision = false;

  // What stands between the scene and every controller's observation (perception.hpp): the
  // camera (exact silhouette or the colour camera), the detector and detection noise. Default:
  // the exact silhouette, no noise.
  PerceptionConfig perception;

  // Iconic input and camera resolution for the baselines (px, 0 = 96, the quick preset's); the
  // policy always uses its model's input size and pixel format.
  int image_size = 0;
  // The camera's side, px, 0 or in [8, 4096]: 0 = the iconic input's size (no resampling). A
  // larger camera is detected at its own resolution and cropped and scaled to the input
  // (Observation::from_circle), as on a robot; at a wide FOV a 96 px camera sees a distant ball as
  // a pixel or two. Pixel lengths in the detection noise are the camera's.
  int camera_resolution = 0;
  // s, > 0 if set: how long the approach may take. Unset: default_max_time_s(scenario,
  // precision), the one rule for every command that runs episodes (eval, demo, dagger).
  std::optional<double> max_time_s;
  // s, >= 0: time from a camera frame to its command reaching the 1 kHz stage, rounded to whole
  // milliseconds. 60 ms by default: an eye-in-hand colour camera's frame reaches a real controller
  // 30-100 ms after its exposure once transfer, decoding, the detector and the network are
  // counted (docs/evaluation.md). 0 = the command is there at once (the figures before it).
  double latency_s = kDefaultLatency;

  // Limits of the controller chain (the control module's defaults). object_width and max_width
  // are set per episode: w_s = 2 R, w_max = the policy's model's gripper_max_width (the width
  // label's normalisation; for the baselines the generator's); stop_speed becomes 0 under
  // `precision`.
  control::ControllerConfig limits;
  IbvsConfig ibvs;
  SuccessCriteria success;

  // Worker threads, each with its own World and Controller; 0 = hardware threads. Results do not
  // depend on it.
  int threads = 0;

  // Throws ConfigError naming the field ("EvalConfig.tilt_deg = 90: expected ...") or two
  // fields that contradict each other (the feed-forward of a controller that has no field, the
  // colour camera's scene options with the exact camera).
  void validate() const;

  // max_time_s, or the scenario's default when it is unset.
  double approach_time_s() const;
};

// How long an approach may take unless told otherwise: 8 s; a moving ball 10 s (it takes longer
// to catch); the precision protocol 12 s (it waits for standstill), whatever the scenario.
double default_max_time_s(Scenario scenario, bool precision);

// `config` with what the policy's model decides unless it is given: the FOV (resolve_fov) and the
// camera mount (bracket_reach: the model's, or 0 for a model without one and the baselines).
// Throws ConfigError if `config` does not validate.
EvalConfig resolve_model_cell(const EvalConfig& config, const nn::ModelSetup* setup);

// `config` with fov_deg 0 resolved: the model's FOV (`setup`, the policy's model's; the middle
// of its range) or, without a setup (the baselines), 70 deg. Throws ConfigError if `config`
// does not validate.
EvalConfig resolve_fov(const EvalConfig& config, const nn::ModelSetup* setup);

// The generator configuration whose sampler draws this evaluation's starts and balls: the
// training defaults (rings, heights, ball box, label limits) with the scenario's approach axis
// and ball placement, the FOV (resolve_fov), the radii and the image size `image_size` (the camera's
// too unless config.camera_resolution says otherwise).
// With `setup` (the policy's model) the gripper opening and the target disc are the model's;
// without, the generator's, the opening widened past the largest ball. Throws ConfigError if
// `config` does not validate or a ball of ball_radius_max does not fit the model's gripper.
expert::GeneratorConfig sampling_config(const EvalConfig& config, int image_size,
                                        const nn::ModelSetup* setup = nullptr);

// The seed of the start-pose stream for evaluation seed `seed` (a fixed mix, so that evaluation
// seed S and dataset seed S draw different starts).
std::uint64_t start_stream_seed(std::uint64_t seed);

}  // namespace seegrasp::eval
