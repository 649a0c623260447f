// Short closed-loop episodes on the simulated Panda through the public controller API: the expert
// (ground truth, through the same Controller and 1 kHz CommandFilter as the network) must grasp
// and lift the object with the physical hand (and reach the virtual gripper's grasp); the
// baselines must behave as documented; results must not depend on threads.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "seegrasp/core/error.hpp"
#include "seegrasp/eval/episode_runner.hpp"
#include "seegrasp/eval/evaluation.hpp"
#include "seegrasp/expert/demo_generator.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/sim/camera.hpp"
#include "seegrasp/sim/grasp_axis.hpp"
#include "seegrasp/sim/object_shape.hpp"
#include "seegrasp/sim/panda.hpp"
#include "seegrasp/vision/circle.hpp"
#include "seegrasp/vision/target_image.hpp"

namespace seegrasp::eval {
namespace {

namespace fs = std::filesystem;

fs::path scratch() {
  const fs::path dir = fs::temp_directory_path() /
                       ("seegrasp_eval_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

EvalConfig small(ControllerKind kind, int episodes = 2) {
  EvalConfig c;
  c.controller = kind;
  c.episodes = episodes;
  c.seed = 7;
  c.threads = 1;
  c.image_size = 64;  // fast renders; the geometry does not depend on it
  c.max_time_s = 6.0;
  return c;
}

// The paper's geometric success rule, no contacts.
EvalConfig virtual_gripper(ControllerKind kind, int episodes = 2) {
  EvalConfig c = small(kind, episodes);
  c.gripper = sim::WorldConfig::Gripper::Virtual;
  // The paper's setting, no latency: its geometric rule judges where the arm is when the
  // controller latches, and 60 ms late the arm has run ~5 mm past it (docs/evaluation.md).
  c.latency_s = 0.0;
  return c;
}

void expect_lifted(const EpisodeResult& r, const EvalConfig& c) {
  EXPECT_TRUE(r.success) << to_string(r.outcome);
  EXPECT_EQ(r.outcome, Outcome::Lifted);
  EXPECT_GE(r.lift_height, c.program.lifted_height);
  EXPECT_LE(r.lift_height, c.program.lift_height + 0.005);
  EXPECT_NEAR(r.grasp_force, c.program.grasp_force, 1.0) << "both pads press with the force";
  EXPECT_GT(r.time_to_lift_s, r.time_to_grasp_s);
  EXPECT_GE(r.displacement_before_grasp, 0.0);
  // The engine's contacts before the grasp (a synergy grasp's pads may touch the object then).
  EXPECT_TRUE(std::isfinite(r.peak_contact_force_before_grasp));
  EXPECT_GE(r.peak_contact_force_before_grasp, 0.0);
}

void expect_within_limits(const EpisodeResult& r, const control::ControllerConfig& limits) {
  // The 1 kHz output obeys the controller's limits (the limiter's guarantee, measured here on the
  // signal the arm received).
  EXPECT_LE(r.peak_speed_command, limits.max_speed * (1 + 1e-9));
  EXPECT_LE(r.peak_accel_command, limits.max_accel * (1 + 1e-6));
  EXPECT_LE(r.peak_jerk_command, limits.max_jerk * (1 + 1e-6));
}

TEST(ClosedLoop, ExpertGraspsAndLiftsTheBallWithThePhysicalHand) {
  const EvalConfig c = small(ControllerKind::Expert, 3);
  const Evaluation e = evaluate(c);
  ASSERT_EQ(e.episodes.size(), 3u);
  for (const EpisodeResult& r : e.episodes) {
    SCOPED_TRACE(::testing::Message() << "episode " << r.index << ": " << to_string(r.outcome)
                                      << ", error " << r.final_error * 1e3 << " mm");
    expect_lifted(r, c);
    EXPECT_TRUE(std::isfinite(r.mass));
    EXPECT_GE(r.mass, c.mass_min);
    EXPECT_LE(r.mass, c.mass_max);
    // Converged on the expert's speed falling below stop_speed, closing during the approach.
    EXPECT_TRUE(std::isfinite(r.time_to_converge_s));
    EXPECT_LT(r.gamma, c.limits.stop_speed);
    EXPECT_GT(r.synergy_max_far, 0.0);
    EXPECT_LT(r.synergy_rank_correlation, 0.0);
    expect_within_limits(r, c.limits);
  }
  EXPECT_DOUBLE_EQ(e.aggregate.lift_success_rate, 1.0);
  EXPECT_TRUE(e.aggregate.physical);
  double largest = 0.0;
  for (const EpisodeResult& r : e.episodes) {
    largest = std::max(largest, r.peak_contact_force_before_grasp);
  }
  EXPECT_DOUBLE_EQ(e.aggregate.contact_force_before_grasp_n_max, largest);
  EXPECT_LE(e.aggregate.contact_force_before_grasp_n_median,
            e.aggregate.contact_force_before_grasp_n_p90);
}

TEST(VirtualGripper, ExpertReachesTheGraspThroughThePublicApi) {
  const EvalConfig c = virtual_gripper(ControllerKind::Expert, 3);
  const Evaluation e = evaluate(c);
  ASSERT_EQ(e.episodes.size(), 3u);
  for (const EpisodeResult& r : e.episodes) {
    SCOPED_TRACE(::testing::Message() << "episode " << r.index << ": " << to_string(r.outcome)
                                      << ", error " << r.final_error * 1e3 << " mm");
    EXPECT_TRUE(r.success);
    EXPECT_EQ(r.outcome, Outcome::Grasped);
    EXPECT_LT(r.final_error, 0.003);  // median <= 3 mm, the virtual gripper's target
    EXPECT_LE(r.final_error, c.success.position_tolerance(r.ball_radius));
    EXPECT_TRUE(std::isfinite(r.time_to_converge_s));
    EXPECT_NEAR(r.final_width, r.object_width, c.success.width_tolerance);
    EXPECT_LT(r.gamma, c.limits.stop_speed);
    EXPECT_GT(r.synergy_max_far, 0.0);
    EXPECT_LT(r.synergy_rank_correlation, 0.0);
    EXPECT_GT(r.table_clearance, 0.0);
    EXPECT_GT(r.path_length, 0.1 * r.start_distance);
    EXPECT_TRUE(std::isnan(r.mass)) << "no material without physics";
    EXPECT_TRUE(std::isnan(r.peak_contact_force_before_grasp)) << "no contacts without physics";
    expect_within_limits(r, c.limits);
  }
  EXPECT_DOUBLE_EQ(e.aggregate.success_rate, 1.0);
  EXPECT_FALSE(e.aggregate.physical);
}

// Records, every approach tick, the box's grasp axis in the image (sim/grasp_axis.hpp).
class GraspAxisLog final : public TickObserver {
 public:
  void on_tick(const TickView& view) override {
    if (view.controller.converged()) return;  // the approach only
    const sim::World& w = view.world;
    last = sim::grasp_axis_angle(w.object(), w.base_T_camera().linear().transpose() *
                                                 w.base_T_object().linear())
               .value_or(0.0);
    if (first_tick) first = last, first_tick = false;
    narrow_side = 2.0 * std::min(w.object().half_extents.x(), w.object().half_extents.y());
  }
  double first = 0.0, last = 0.0, narrow_side = 0.0;
  bool first_tick = true;
};

TEST(TurnHand, TheExpertLinesTheFingersUpWithABoxsNarrowSideAndLiftsIt) {
  EvalConfig c = small(ControllerKind::Expert, 4);
  c.objects = {sim::ObjectShape::Kind::Box};
  c.funnel_slope = 0.5;
  c.turn_hand = true;
  std::vector<GraspAxisLog> logs(4);
  EvaluateOptions options;
  options.prepare_episode = [&](std::uint64_t i, EpisodeOptions& e) { e.observer = &logs[i]; };
  const Evaluation turned = evaluate(c, options);
  double largest_start = 0.0;
  for (std::size_t i = 0; i < logs.size(); ++i) {
    EXPECT_LT(std::abs(logs[i].last), 0.1) << "episode " << i << " started at " << logs[i].first;
    largest_start = std::max(largest_start, std::abs(logs[i].first));
    EXPECT_TRUE(turned.episodes[i].success) << to_string(turned.episodes[i].outcome);
    // w_s is the box's narrower side, what the fingers now face.
    EXPECT_NEAR(turned.episodes[i].object_width, logs[i].narrow_side, 1e-9);
  }
  EXPECT_GT(largest_start, 0.3) << "the draws should need a turn";
  // Without the turn the hand keeps the yaw it started with.
  c.turn_hand = false;
  std::vector<GraspAxisLog> kept(4);
  options.prepare_episode = [&](std::uint64_t i, EpisodeOptions& e) { e.observer = &kept[i]; };
  evaluate(c, options);
  for (std::size_t i = 0; i < kept.size(); ++i) {
    EXPECT_NEAR(kept[i].last, kept[i].first, 0.05) << "episode " << i;
  }
  // Only the expert has a yaw to command.
  c.turn_hand = true;
  c.controller = ControllerKind::Sequential;
  EXPECT_THROW(c.validate(), ConfigError);
}

TEST(TurnHand, TheExpertLiftsACanLyingOnItsSideAndAFixedHandIsToldItDoesNotFit) {
  EvalConfig c = small(ControllerKind::Expert, 2);
  c.objects = {sim::ObjectShape::Kind::LyingCylinder};
  c.funnel_slope = 0.5;
  c.turn_hand = true;
  const Evaluation e = evaluate(c);
  for (const EpisodeResult& r : e.episodes) {
    expect_lifted(r, c);
    EXPECT_LT(r.object_width, 0.0705);  // its diameter, at most 70 mm
  }
  // Facing its length the hand cannot close on it: refused, naming the episode and the fix.
  c.turn_hand = false;
  c.episodes = 20;
  try {
    evaluate(c);
    ADD_FAILURE() << "expected a lying cylinder wider than the hand in 20 random yaws";
  } catch (const ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("--turn-hand"), std::string::npos) << error.what();
  }
}

TEST(ClosedLoop, TheExpertLiftsTallCansWithoutPressingOnThem) {
  // Cans up to 105 mm tall and 70 mm wide: grasped 25 mm below the lid, passed open and centred.
  EvalConfig c = small(ControllerKind::Expert, 6);
  c.objects = {sim::ObjectShape::Kind::Cylinder};
  c.funnel_slope = 0.5;
  const Evaluation e = evaluate(c);
  for (const EpisodeResult& r : e.episodes) {
    EXPECT_EQ(r.outcome, Outcome::Lifted) << "episode " << r.index << ": " << to_string(r.outcome);
    EXPECT_LT(r.peak_contact_force_before_grasp, 10.0) << "episode " << r.index;
  }
}

TEST(ClosedLoop, TheReflexRateCountsTheEpisodesTheReflexStopped) {
  // The straight field's oblique approaches brush some cans lying on their side with a pad
  // (the funnel is what avoids most of it): with a reflex at 2 N some are stopped.
  EvalConfig c = small(ControllerKind::Expert, 12);
  c.objects = {sim::ObjectShape::Kind::LyingCylinder};
  c.turn_hand = true;
  c.funnel_slope = 0.0;
  c.program.collision_reflex_force = 2.0;
  const Evaluation e = evaluate(c);
  int stopped = 0;
  for (const EpisodeResult& r : e.episodes) stopped += r.outcome == Outcome::CollisionReflex;
  ASSERT_GT(stopped, 0) << "expected the reflex to stop at least one of 12 straight approaches to a lying can";
  EXPECT_DOUBLE_EQ(e.aggregate.collision_reflex_rate, stopped / 12.0);
  EXPECT_NE(to_json(e).find("\"collision_reflex_rate\""), std::string::npos);
  c.program.collision_reflex_force.reset();
  EXPECT_EQ(evaluate(c).aggregate.collision_reflex_rate, 0.0);
}

TEST(ClosedLoop, DensityMassesFollowTheObjectsVolume) {
  EvalConfig c = small(ControllerKind::Expert, 3);
  c.mass_model = MassModel::Density;
  c.mass_min = c.mass_max = 5.0;  // ignored by the density model
  const Evaluation e = evaluate(c);
  const sim::DensityRange range = sim::typical_density(sim::ObjectShape::Kind::Sphere);
  for (const EpisodeResult& r : e.episodes) {
    const double volume = 4.0 / 3.0 * std::numbers::pi * std::pow(r.ball_radius, 3);
    EXPECT_GE(r.mass / volume, range.min * (1 - 1e-12)) << "episode " << r.index;
    EXPECT_LE(r.mass / volume, range.max * (1 + 1e-12)) << "episode " << r.index;
  }
}

TEST(ClosedLoop, AHeavyObjectInAWeakGraspSlips) {
  // 2 kg (19.6 N) against at most 2 pads x 2 N x the friction: the grasp closes on both pads and
  // the lift leaves the object behind.
  EvalConfig c = small(ControllerKind::Expert, 1);
  c.mass_min = c.mass_max = 2.0;
  c.friction_min = c.friction_max = 0.5;
  c.program.grasp_force = 2.0;
  const Evaluation e = evaluate(c);
  ASSERT_EQ(e.episodes.size(), 1u);
  const EpisodeResult& r = e.episodes.front();
  EXPECT_EQ(r.outcome, Outcome::Slipped) << to_string(r.outcome);
  EXPECT_FALSE(r.success);
  EXPECT_LT(r.lift_height, c.program.lifted_height);
}

// Records the episode's neighbours as the world had them at the first tick.
struct NeighbourProbe : TickObserver {
  std::vector<sim::Neighbour> placed;
  Eigen::Vector3d object = Eigen::Vector3d::Zero();
  bool seen = false;
  void on_tick(const TickView& view) override {
    if (seen) return;
    placed = view.world.scene().neighbours;
    object = view.world.base_p_object();
    seen = true;
  }
};

TEST(Clutter, NeighboursStandAroundTheObjectAsConfigured) {
  EvalConfig c = small(ControllerKind::Expert, 6);
  c.scenario = Scenario::Clutter;
  EpisodeRunner runner(c, sim::panda::load());
  for (std::uint64_t i = 0; i < 6; ++i) {
    NeighbourProbe probe;
    const EpisodeResult r = runner.run(i, EpisodeOptions{.observer = &probe});
    ASSERT_TRUE(probe.seen);
    EXPECT_EQ(r.neighbours, static_cast<int>(probe.placed.size()));
    EXPECT_GE(r.neighbours, c.clutter.neighbours_min);
    EXPECT_LE(r.neighbours, c.clutter.neighbours_max);
    for (const sim::Neighbour& n : probe.placed) {
      const Eigen::Vector3d d = n.base_T_neighbour.translation() - probe.object;
      const double along_table = std::hypot(d.x(), d.y());
      EXPECT_GE(along_table, c.clutter.distance_min - 1e-3) << "episode " << i;
      EXPECT_LE(along_table, c.clutter.distance_max + 1e-3) << "episode " << i;
      // Resting on the table: its lowest point at the table's height.
      const double bottom = n.base_T_neighbour.translation().z() -
                            n.shape.support(n.base_T_neighbour.linear().transpose() *
                                            -Eigen::Vector3d::UnitZ());
      EXPECT_NEAR(bottom, 0.0, 1e-9) << "episode " << i;
    }
    EXPECT_TRUE(std::isfinite(r.neighbour_displacement));
    EXPECT_EQ(r.neighbour_disturbed, r.neighbour_displacement > c.clutter.disturbed_distance);
  }
}

TEST(Clutter, ANeighbourInTheFingersWayIsCountedAsDisturbed) {
  // Neighbours touching the ball all round: the closing fingers cannot miss them.
  EvalConfig c = small(ControllerKind::Expert, 3);
  c.scenario = Scenario::Clutter;
  c.clutter.neighbours_min = c.clutter.neighbours_max = 6;
  c.clutter.distance_min = 0.05;
  c.clutter.distance_max = 0.07;
  c.clutter.gap_min = 0.0;
  c.clutter.size_min = c.clutter.size_max = 0.02;
  const Evaluation e = evaluate(c);
  int disturbed = 0;
  for (const EpisodeResult& r : e.episodes) disturbed += r.neighbour_disturbed ? 1 : 0;
  EXPECT_GE(disturbed, 1);
  EXPECT_DOUBLE_EQ(e.aggregate.neighbour_disturbed_rate, disturbed / 3.0);

  // The static scenario has no neighbours: the rate is not a number there, not 0.
  EvalConfig plain = small(ControllerKind::Expert, 1);
  const Evaluation s = evaluate(plain);
  EXPECT_EQ(s.episodes.front().neighbours, 0);
  EXPECT_TRUE(std::isnan(s.aggregate.neighbour_disturbed_rate));
}

TEST(Latency, EveryCommandReachesTheArmSixtyMillisecondsAfterItsFrameByDefault) {
  EXPECT_DOUBLE_EQ(EvalConfig{}.latency_s, 0.06);
  for (const double latency : {0.0, 0.06}) {
    EvalConfig c = small(ControllerKind::Expert, 1);
    c.latency_s = latency;
    EpisodeRunner runner(c, sim::panda::load());
    const EpisodeResult r = runner.run(0, EpisodeOptions{.keep_trace = true});
    ASSERT_GE(r.ticks.size(), 3u);
    // The first frame's command, sent at 0, reaches the 1 kHz loop at 60 ms: the first period
    // (0-40 ms) runs on nothing, the second (40-80 ms) on it from 20 ms in.
    if (latency == 0.0) {
      EXPECT_GT(r.ticks[0].sent_mean.norm(), 0.0);
    } else {
      EXPECT_EQ(r.ticks[0].sent_mean.norm(), 0.0);
      EXPECT_GT(r.ticks[1].sent_mean.norm(), 0.0);
    }
    // The expert still grasps and lifts with the late commands.
    expect_lifted(r, c);
  }
}

// What the cell looked like at an episode's first tick.
struct MountProbe : TickObserver {
  double reach = 0.0;
  double target_radius = 0.0;  // px, the controller's target disc
  bool seen = false;
  void on_tick(const TickView& view) override {
    if (seen) return;
    reach = view.world.camera_reach();
    const auto disc = vision::circle_from_mask(view.controller.target_image(),
                                               vision::MaskEncoding::Coverage);
    target_radius = disc ? disc->radius : 0.0;
    seen = true;
  }
};

TEST(Bracket, OneMountForEveryObjectAndEachSizeClassItsOwnTarget) {
  EvalConfig c = small(ControllerKind::Expert, 8);
  c.bracket_reach = 0.095;
  c.size_classes = 2;
  EpisodeRunner runner(c, sim::panda::load());
  double small_class_disc = 0.0, large_class_disc = 0.0;
  for (std::uint64_t i = 0; i < 8; ++i) {
    MountProbe probe;
    const EpisodeResult r = runner.run(i, EpisodeOptions{.observer = &probe});
    ASSERT_TRUE(probe.seen);
    EXPECT_NEAR(probe.reach, 0.095, 1e-9) << "episode " << i;
    const int expected_class = r.object_size < 0.5 * (c.ball_radius_min + c.ball_radius_max) ? 0 : 1;
    EXPECT_EQ(r.size_class, expected_class) << "episode " << i << ", size " << r.object_size;
    (r.size_class == 0 ? small_class_disc : large_class_disc) = probe.target_radius;
    EXPECT_GE(r.object_size, r.size_bin_min);
    EXPECT_LE(r.object_size, r.size_bin_max);
    expect_lifted(r, c);
  }
  // A larger nominal object makes a larger disc at the same distance.
  ASSERT_GT(small_class_disc, 0.0);
  ASSERT_GT(large_class_disc, 0.0);
  EXPECT_GT(large_class_disc, small_class_disc + 0.5);

  // Without a bracket the mount follows each object's stopping distance.
  EvalConfig adjustable = small(ControllerKind::Expert, 2);
  EpisodeRunner per_object(adjustable, sim::panda::load());
  for (std::uint64_t i = 0; i < 2; ++i) {
    MountProbe probe;
    const EpisodeResult r = per_object.run(i, EpisodeOptions{.observer = &probe});
    EXPECT_NEAR(probe.reach, r.grasp_distance, 1e-9);
    EXPECT_EQ(r.size_class, -1);
  }
}

TEST(Bracket, SuccessIsReportedPerSizeBin) {
  EvalConfig c = small(ControllerKind::Expert, 6);
  const Evaluation e = evaluate(c);
  ASSERT_FALSE(e.aggregate.per_size.empty());
  int episodes = 0, successes = 0;
  double last_max = c.ball_radius_min;
  for (const Aggregate::PerSize& b : e.aggregate.per_size) {
    EXPECT_GE(b.size_min, last_max - 1e-12);
    last_max = b.size_max;
    episodes += b.episodes;
    successes += b.successes;
  }
  EXPECT_EQ(episodes, e.aggregate.episodes);
  EXPECT_EQ(successes, e.aggregate.successes);
}

TEST(SuccessRule, AConvergedGraspOutsideTheToleranceFails) {
  EvalConfig c = virtual_gripper(ControllerKind::Expert, 1);
  c.success.position_tolerance_fraction = 0.001;  // 0.03-0.05 mm: tighter than the stop rule
  const EpisodeResult r = evaluate(c).episodes.front();
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.outcome, Outcome::ConvergedOffTarget);
  EXPECT_TRUE(std::isfinite(r.time_to_converge_s));
}

TEST(SuccessRule, FingersInASteepTableFailTheGrasp) {
  // Same approach and error as on a flat table; only the slope under the ball changes.
  EvalConfig c = virtual_gripper(ControllerKind::Expert, 6);
  c.tilt_deg = 60.0;
  const Evaluation e = evaluate(c);
  int collisions = 0;
  for (const EpisodeResult& r : e.episodes) {
    EXPECT_TRUE(std::isfinite(r.tilt_azimuth_deg));
    if (r.outcome == Outcome::TableCollision) {
      ++collisions;
      EXPECT_FALSE(r.success);
      EXPECT_LT(r.table_clearance, 0.0);
    } else {
      EXPECT_GE(r.table_clearance, 0.0) << to_string(r.outcome);
    }
  }
  EXPECT_GE(collisions, 1) << "at 60 deg most azimuths put a finger in the slope";
}

TEST(SuccessRule, FingersTurnedAlongTheLevelLineClearTheSameSlope) {
  // The same episodes as above with the hand turned at the start so the fingers close along the
  // slope's level line: every grasp clears the table.
  EvalConfig c = virtual_gripper(ControllerKind::Expert, 6);
  c.tilt_deg = 60.0;
  c.align_fingers = true;
  const Evaluation e = evaluate(c);
  for (const EpisodeResult& r : e.episodes) {
    EXPECT_NE(r.outcome, Outcome::TableCollision);
    EXPECT_GE(r.table_clearance, 0.0);
  }
  EXPECT_EQ(e.aggregate.successes, e.aggregate.episodes);
}

TEST(ClosedLoop, SequentialOpenKeepsTheGripperOpenUntilItConverges) {
  EvalConfig c = small(ControllerKind::Sequential, 1);
  c.sequential_open = true;
  const EpisodeResult r = evaluate(c).episodes.front();
  expect_lifted(r, c);
  EXPECT_EQ(r.synergy_max_far, 0.0) << "no closing before arrival";
  EXPECT_NEAR(r.ew, 1.0, 1e-6) << "fully open when it converged";
  // Closing only after stopping lifts later than the expert's synergy.
  const Evaluation expert = evaluate(small(ControllerKind::Expert, 1));
  EXPECT_GT(r.time_to_lift_s, expert.episodes.front().time_to_lift_s);
}

TEST(ClosedLoop, SequentialPreShapesTheHandToTheObjectPlusTheMargin) {
  const EvalConfig c = small(ControllerKind::Sequential, 1);
  EpisodeRunner runner(c, sim::panda::load());
  const EpisodeResult r = runner.run(0, {.keep_trace = true});
  expect_lifted(r, c);
  // From the second half of the approach until it stops: the object's width plus the margin.
  int approach = 0, preshaped = 0;
  for (const TickRecord& t : r.ticks) {
    if (t.phase != EpisodePhase::Approach || t.status != control::Status::Approaching) continue;
    ++approach;
    if (t.time > 0.5 * r.time_to_converge_s) {
      ++preshaped;
      EXPECT_NEAR(t.width, r.object_width + c.preshape_margin, 1e-6) << "t " << t.time;
    }
  }
  EXPECT_GT(preshaped, 5);
  EXPECT_GT(approach, preshaped);
}

TEST(ClosedLoop, IbvsGraspsWithKnownIntrinsicsAndBallSize) {
  const EvalConfig c = small(ControllerKind::Ibvs, 2);
  const Evaluation e = evaluate(c);
  for (const EpisodeResult& r : e.episodes) {
    SCOPED_TRACE(::testing::Message() << "error " << r.final_error * 1e3 << " mm");
    expect_lifted(r, c);
  }
}

TEST(ClosedLoop, AnObjectWiderThanTheHandIsRefusedNotClamped) {
  EvalConfig c = small(ControllerKind::Expert, 1);
  c.ball_radius_max = 0.045;  // 90 mm: the Franka Hand opens to 80
  try {
    evaluate(c);
    ADD_FAILURE() << "accepted a ball wider than the hand";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("gripper_max_width"), std::string::npos) << e.what();
  }
}

TEST(ClosedLoop, PrecisionProtocolRunsTheExpertToStandstill) {
  EvalConfig c = small(ControllerKind::Expert, 1);
  c.precision = true;
  c.max_time_s = 10.0;
  const EpisodeResult r = evaluate(c).episodes.front();
  EXPECT_TRUE(r.standstill);
  EXPECT_EQ(r.outcome, Outcome::Standstill);
  EXPECT_TRUE(std::isnan(r.time_to_converge_s)) << "stop threshold 0: never latches";
  EXPECT_LT(r.gamma, 0.002);
  EXPECT_LT(r.final_error, 0.001);
  EXPECT_NEAR(r.ew, 0.0, 1e-6) << "the expert is closed inside its tail";
  EXPECT_TRUE(r.success);
}

TEST(ClosedLoop, ExpertGraspsABallMovingAtThreeCentimetresPerSecond) {
  EvalConfig c = small(ControllerKind::Expert, 2);  // episode 0 a line, 1 a circle
  c.scenario = Scenario::Dynamic;
  c.target_speed = 0.03;
  c.max_time_s = 10.0;
  const Evaluation e = evaluate(c);
  for (const EpisodeResult& r : e.episodes) {
    SCOPED_TRACE(::testing::Message() << "error " << r.final_error * 1e3 << " mm");
    expect_lifted(r, c);
  }
}

TEST(ClosedLoop, SideScenarioLooksHorizontallyAtABallInTheAir) {
  EvalConfig c = small(ControllerKind::Expert, 1);
  c.scenario = Scenario::Side;
  EpisodeRunner runner(c, sim::panda::load());
  const EpisodeResult r = runner.run(0, {.keep_trace = true});
  expect_lifted(r, c);
  EXPECT_TRUE(std::isnan(r.table_clearance)) << "no table under a ball held in the air";
  ASSERT_FALSE(r.ticks.empty());
  // The camera moved along base +y toward the ball (its optical axis), at a height.
  Eigen::Vector3d travel = Eigen::Vector3d::Zero();
  for (const TickRecord& t : r.ticks) {
    if (t.phase == EpisodePhase::Approach) travel = t.base_p_camera - r.ticks.front().base_p_camera;
  }
  EXPECT_GT(r.ticks.front().base_p_ball.z(), 0.25);
  EXPECT_GT(travel.y(), 0.5 * travel.norm());
}

TEST(ClosedLoop, PolicyWithATinyRandomModelRunsThroughControllerLoad) {
  // An untrained network: no claim about success, only that the whole path (load, inference,
  // the end-of-episode probe) runs and reports finite metrics.
  nn::Model m = nn::Model::random(nn::Architecture::quick(), 3);
  m.label_normalization = nn::LabelNormalization{{-0.5, -0.5, -0.5, 0.0}, {0.5, 0.5, 0.5, 1.0}};
  const fs::path model = scratch() / "random_quick.safetensors";
  nn::save_model(m, model);
  EvalConfig c = small(ControllerKind::Policy, 1);
  c.model = model;
  c.max_time_s = 1.0;
  const EpisodeResult r = evaluate(c).episodes.front();
  EXPECT_NE(r.outcome, Outcome::StartFailed);
  EXPECT_TRUE(std::isfinite(r.gamma));
  EXPECT_TRUE(std::isfinite(r.ew));
  EXPECT_TRUE(std::isnan(r.yaw_rate)) << "a model without a yaw output has no yaw to report";
  expect_within_limits(r, c.limits);
  // A model that turns the hand reports the yaw rate it still commands beside gamma and e_w,
  // within its range.
  nn::Architecture turning = nn::Architecture::quick();
  turning.yaw_output = true;
  nn::Model t = nn::Model::random(turning, 3);
  t.label_normalization = m.label_normalization;
  t.label_normalization->yaw_rate_limit = 0.8;
  t.setup = nn::ModelSetup{};
  t.setup->iconic_shape = vision::IconicShape::Ellipse;
  nn::save_model(t, model);
  c.objects = {sim::ObjectShape::Kind::Box};
  const EpisodeResult y = evaluate(c).episodes.front();
  ASSERT_TRUE(std::isfinite(y.yaw_rate));
  EXPECT_LE(std::abs(y.yaw_rate), 0.8);
  EXPECT_NE(to_json(evaluate(c)).find("\"yaw_rate_rad_s\""), std::string::npos);
  fs::remove(model);
}

// The model says what it was trained for; the evaluation builds its cell from that: the camera
// FOV, the target disc (both set the grasp distance) and the gripper's opening.
TEST(EpisodeRunner, UsesTheModelsSetupAndReadsTheModelFileOnce) {
  nn::Model m = nn::Model::random(nn::Architecture::quick(), 3);
  m.label_normalization = nn::LabelNormalization{{-0.5, -0.5, -0.5, 0.0}, {0.5, 0.5, 0.5, 1.0}};
  m.setup = nn::ModelSetup{.gripper_max_width = 0.12,
                           .camera_fov_deg_min = 90.0,
                           .camera_fov_deg_max = 90.0,
                           .target_radius_fraction = 0.3};
  const fs::path model = scratch() / "setup_quick.safetensors";
  nn::save_model(m, model);
  EvalConfig c = small(ControllerKind::Policy, 2);
  c.model = model;
  c.max_time_s = 0.4;
  c.threads = 1;
  EpisodeRunner runner(c, sim::panda::load(), load_policy_model(c));
  EXPECT_EQ(runner.config().fov_deg, 90.0);  // fov_deg 0: the model's
  // Every episode's controller comes from the model read above, not from the file.
  fs::remove(model);
  const EpisodeResult r = runner.run(0, EpisodeOptions{.keep_trace = true});
  EXPECT_NE(r.outcome, Outcome::StartFailed);
  EXPECT_NEAR(r.grasp_distance, sim::grasp_distance(r.ball_radius, 90.0, {.radius_fraction = 0.3}),
              1e-12);
  ASSERT_FALSE(r.ticks.empty());
  // The fingers start at the model's opening and close from there at max_width_speed.
  EXPECT_NEAR(r.ticks.front().width, 0.12, c.limits.max_width_speed * 0.04 + 1e-9);
  EXPECT_NO_THROW(runner.run(1));

  // evaluate() reads it once too: deleting the file after the first episode changes nothing.
  nn::save_model(m, model);
  c.episodes = 3;
  EvaluateOptions options;
  options.on_progress = [&](int done, int) {
    if (done == 1) fs::remove(model);
  };
  const Evaluation e = evaluate(c, options);
  EXPECT_EQ(e.config.fov_deg, 90.0);
  for (const EpisodeResult& episode : e.episodes) EXPECT_NE(episode.outcome, Outcome::StartFailed);
  c.fov_deg = 70.0;  // the paper's FOV experiment: allowed, evaluated at the FOV asked for
  EXPECT_EQ(EpisodeRunner(c, sim::panda::load(), std::make_shared<const nn::Model>(m))
                .config()
                .fov_deg,
            70.0);
  // A ball the model's gripper cannot hold is refused, naming the field.
  c.ball_radius_max = 0.065;
  EXPECT_THROW(EpisodeRunner(c, sim::panda::load(), std::make_shared<const nn::Model>(m)),
               ConfigError);
}

// A model trained with per-camera targets keeps its one camera mount at any FOV: the episode's
// target is the evaluated camera's image of the object at the reference camera's grasp distance.
TEST(EpisodeRunner, APerCameraTargetModelStopsAtTheReferenceCamerasDistanceAtAnyFov) {
  nn::Model m = nn::Model::random(nn::Architecture::quick(), 3);
  m.label_normalization = nn::LabelNormalization{{-0.5, -0.5, -0.5, 0.0}, {0.5, 0.5, 0.5, 1.0}};
  m.setup = nn::ModelSetup{.gripper_max_width = 0.08,
                           .camera_fov_deg_min = 60.0,
                           .camera_fov_deg_max = 140.0,
                           .target_radius_fraction = 0.25,
                           .target_reference_fov_deg = 70.0};
  EvalConfig c = small(ControllerKind::Policy, 1);
  c.model = "per_camera.safetensors";  // named only: the runner is handed the model itself
  c.max_time_s = 0.2;
  c.threads = 1;
  for (const double fov : {135.0, 70.0}) {
    c.fov_deg = fov;
    const expert::GeneratorConfig g = sampling_config(c, 96, &*m.setup);
    EXPECT_NEAR(g.world.target.radius_fraction,
                vision::target_for_camera({.radius_fraction = 0.25}, 70.0, fov).radius_fraction,
                1e-15);
    EpisodeRunner runner(c, sim::panda::load(), std::make_shared<const nn::Model>(m));
    const EpisodeResult r = runner.run(0);
    EXPECT_NE(r.outcome, Outcome::StartFailed);
    EXPECT_NEAR(r.grasp_distance,
                sim::grasp_distance(r.ball_radius, 70.0, {.radius_fraction = 0.25}), 1e-9)
        << "fov " << fov;
  }
}

TEST(Evaluation, SameSeedGivesTheSameJsonWhateverTheThreadCount) {
  EvalConfig c = small(ControllerKind::Expert, 3);
  c.max_time_s = 4.0;
  const std::string one = to_json(evaluate(c));
  c.threads = 2;
  const std::string two = to_json(evaluate(c));
  EXPECT_EQ(one, two);
  c.seed = 8;
  EXPECT_NE(to_json(evaluate(c)), one);
}

TEST(EpisodeRunner, StartsComeFromTheGeneratorsSamplerOnAHeldOutStream) {
  const EvalConfig c = small(ControllerKind::Expert, 1);
  EXPECT_NE(start_stream_seed(c.seed), c.seed);
  expert::DemoGenerator sampler(sampling_config(c, 64));
  const expert::DemoStart held_out = sampler.sample_start(start_stream_seed(c.seed), 0);
  const expert::DemoStart training = sampler.sample_start(c.seed, 0);
  EpisodeRunner runner(c, sim::panda::load());
  const EpisodeResult r = runner.run(0);
  EXPECT_EQ(r.ball_radius, held_out.ball_radius);
  EXPECT_EQ(r.base_p_ball_start, held_out.base_p_ball);
  EXPECT_NE(r.base_p_ball_start, training.base_p_ball);
}

TEST(EvalConfig, RejectsBadOptionsNamingTheField) {
  auto rejects = [](auto edit, const char* field) {
    EvalConfig c;
    edit(c);
    try {
      c.validate();
      ADD_FAILURE() << "accepted a bad " << field;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  rejects([](EvalConfig& c) { c.episodes = 0; }, "episodes");
  rejects([](EvalConfig& c) { c.fov_deg = 180; }, "fov_deg");
  rejects([](EvalConfig& c) { c.tilt_deg = 85; }, "tilt_deg");
  rejects([](EvalConfig& c) { c.scenario = Scenario::Side; c.tilt_deg = 30; }, "tilt_deg");
  rejects([](EvalConfig& c) { c.target_speed = -0.01; }, "target_speed");
  rejects([](EvalConfig& c) { c.ball_radius_max = 0.01; }, "ball_radius_max");
  rejects([](EvalConfig& c) { c.objects.clear(); }, "objects");
  rejects([](EvalConfig& c) { c.mass_max = 0.01; }, "mass_max");
  rejects([](EvalConfig& c) { c.program.lifted_height = 0.2; }, "lifted_height");
  rejects([](EvalConfig& c) { c.program.collision_reflex_force = 0.0; }, "collision_reflex_force");
  rejects([](EvalConfig& c) { c.program.collision_reflex_force = NAN; }, "collision_reflex_force");
  rejects([](EvalConfig& c) { c.tilt_deg = 30; }, "tilt_deg");  // physical: no slope
  rejects([](EvalConfig& c) { c.controller = ControllerKind::Policy; }, "model");
  rejects([](EvalConfig& c) { c.max_time_s = NAN; }, "max_time_s");
  rejects([](EvalConfig& c) { c.limits.max_speed = 0; }, "max_speed");
  EXPECT_THROW(parse_scenario("upside-down", "--scenario"), ConfigError);
  EXPECT_THROW(parse_controller("pid", "--controller"), ConfigError);
  EXPECT_EQ(parse_scenario("static", "--scenario"), Scenario::StaticTable);
}

}  // namespace
}  // namespace seegrasp::eval
