#include "seegrasp/expert/demo_generator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>

#include "expert_test_util.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/expert/hand_turn.hpp"
#include "seegrasp/sim/grasp_axis.hpp"
#include "seegrasp/sim/sphere_renderer.hpp"
#include "seegrasp/sim/world.hpp"
#include "seegrasp/vision/circle.hpp"
#include "seegrasp/vision/iconic.hpp"
#include "seegrasp/vision/target_image.hpp"

namespace seegrasp::expert {
namespace {

using test::panda;
using test::small_config;

cv::Mat image_of(const dataset::Demo& demo, const dataset::ImageFormat& f, std::size_t k) {
  // A view of sample k (the demo outlives it in every use below).
  return cv::Mat(f.height, f.width, CV_MAKETYPE(CV_8U, f.channels),
                 const_cast<std::uint8_t*>(demo.current_images.data() + k * f.bytes()));
}

Eigen::Vector3d command_velocity(const dataset::Demo& d, std::size_t k) {
  return Eigen::Vector3d(d.states.command[4 * k], d.states.command[4 * k + 1],
                         d.states.command[4 * k + 2]);
}

// Generates a few demonstrations once for the tests that only read them.
class Rollouts : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    generator_ = new DemoGenerator(small_config(), panda());
    results_ = new std::vector<DemoResult>();
    for (std::uint64_t i = 0; i < 10; ++i) results_->push_back(generator_->generate(11, i));
  }
  static void TearDownTestSuite() {
    delete results_;
    delete generator_;
  }
  static DemoGenerator* generator_;
  static std::vector<DemoResult>* results_;
};
DemoGenerator* Rollouts::generator_ = nullptr;
std::vector<DemoResult>* Rollouts::results_ = nullptr;

TEST_F(Rollouts, EveryDemonstrationConvergesAndEndsWithSamplesAtTheGoal) {
  const GeneratorConfig& c = generator_->config();
  for (const DemoResult& r : *results_) {
    ASSERT_TRUE(r.converged);
    EXPECT_LT(r.final_error, c.goal_tolerance);
    const dataset::Demo& d = r.demo;
    ASSERT_GT(d.num_samples, static_cast<std::size_t>(c.goal_ticks));
    for (std::size_t k = d.num_samples - c.goal_ticks; k < d.num_samples; ++k) {
      const Eigen::Vector3d camera_p_goal = test::camera_p_goal_from_states(
          c, &d.states.camera_pose[7 * k], &d.states.ball_position[3 * k], d.ball_radius);
      EXPECT_LT(camera_p_goal.norm(), c.goal_tolerance) << "sample " << k;
    }
  }
}

TEST_F(Rollouts, TheLastImageOfEveryDemonstrationIsTheTargetImage) {
  const dataset::ImageFormat f = generator_->image_format();
  const vision::Circle target = vision::target_circle(f.width, generator_->config().world.target);
  for (const DemoResult& r : *results_) {
    const cv::Mat last = image_of(r.demo, f, r.demo.num_samples - 1);
    // The same disc: centre and radius re-measured from the pixels, and the pixels themselves.
    const auto circle = vision::circle_from_mask(last);
    ASSERT_TRUE(circle.has_value());
    EXPECT_NEAR(circle->centre.x, target.centre.x, 0.1);
    EXPECT_NEAR(circle->centre.y, target.centre.y, 0.1);
    EXPECT_NEAR(circle->radius, target.radius, 0.1);
    cv::Mat diff;
    cv::absdiff(last, generator_->target_image(), diff);
    double worst = 0;
    cv::minMaxLoc(diff, nullptr, &worst);
    EXPECT_LE(worst, 16) << "max pixel difference to the target image";
    EXPECT_LT(cv::mean(diff)[0], 0.5);
    // And the first image is not: the test would notice a generator that records the target.
    cv::absdiff(image_of(r.demo, f, 0), generator_->target_image(), diff);
    EXPECT_GT(cv::mean(diff)[0], 5.0);
  }
}

TEST_F(Rollouts, VelocityReachesZeroAtTheGraspPose) {
  // Eq. 2 arrives at rest: the commanded speed falls to (nearly) zero where the ball is at the
  // gripper's reach, and it shrinks monotonically over the final approach.
  const GeneratorConfig& c = generator_->config();
  for (const DemoResult& r : *results_) {
    const dataset::Demo& d = r.demo;
    const std::size_t n = d.num_samples;
    EXPECT_LT(command_velocity(d, n - 1).norm(), c.field.final_gain * c.goal_tolerance);
    EXPECT_LT(command_velocity(d, n - 1).norm(), 0.1 * command_velocity(d, 0).norm());
    for (std::size_t k = n / 2; k + 1 < n; ++k) {
      EXPECT_LE(command_velocity(d, k + 1).norm(), command_velocity(d, k).norm() + 1e-3)
          << "sample " << k;
    }
  }
}

TEST_F(Rollouts, PositionFollowsTheQuadraticOfEq2) {
  // In the quadratic phase the physical distance is d(t) = a' (T - t)^2 / 2 with the deceleration
  // a' = a reference_radius / R of a ball of radius R, so sqrt(d) falls linearly in time at
  // sqrt(a' / 2) per second, whatever the start. Measured on the simulated arm, so the tolerance
  // covers its tracking (the first ticks, accelerating from rest, are left out).
  const GeneratorConfig& c = generator_->config();
  int checked = 0;
  for (const DemoResult& r : *results_) {
    const dataset::Demo& d = r.demo;
    const double scale = c.field.reference_radius / d.ball_radius;
    const double expected = std::sqrt(c.field.deceleration * scale / 2.0);
    std::vector<double> t, s;
    for (std::size_t k = 3; k < d.num_samples; ++k) {
      const double dref =
          scale * test::camera_p_goal_from_states(c, &d.states.camera_pose[7 * k],
                                                  &d.states.ball_position[3 * k], d.ball_radius)
                      .norm();
      if (dref < 4 * c.field.tail_distance()) break;
      t.push_back(d.states.time[k]);
      s.push_back(std::sqrt(dref / scale));
    }
    if (t.size() < 8) continue;
    // Least-squares line through (t, sqrt(d_ref)).
    const double n = static_cast<double>(t.size());
    double st = 0, ss = 0, stt = 0, sts = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
      st += t[i], ss += s[i], stt += t[i] * t[i], sts += t[i] * s[i];
    }
    const double slope = (n * sts - st * ss) / (n * stt - st * st);
    const double intercept = (ss - slope * st) / n;
    // Measured: within 3% (each tick holds its command, so the arm runs slightly ahead of the
    // continuous curve), residuals below 1e-3 sqrt(m).
    EXPECT_NEAR(-slope, expected, 0.05 * expected);
    for (std::size_t i = 0; i < t.size(); ++i) {
      EXPECT_NEAR(s[i], intercept + slope * t[i], 3e-3) << "t = " << t[i];
    }
    ++checked;
  }
  EXPECT_GE(checked, 5);
}

TEST_F(Rollouts, WidthClosesLinearlyInTimeToTheObjectWidth) {
  // Eq. 3: while closing, the width falls linearly in time, at (reference_radius / R) /
  // close_time per second of the normalised width, and ends exactly at the object's width 2R.
  const GeneratorConfig& c = generator_->config();
  int checked = 0;
  for (const DemoResult& r : *results_) {
    const dataset::Demo& d = r.demo;
    const double w_s = 2 * d.ball_radius;
    EXPECT_DOUBLE_EQ(d.states.command[4 * (d.num_samples - 1) + 3], w_s);
    EXPECT_EQ(d.actions[4 * (d.num_samples - 1) + 3], 0.0f);
    if (d.actions[3] < 1.0f) continue;  // started inside the closing phase: no full ramp
    std::vector<double> t, w;
    for (std::size_t k = 0; k < d.num_samples; ++k) {
      const double n = d.actions[4 * k + 3];
      // Physical width maps back from the label: w_s + n (w_max - w_s).
      EXPECT_NEAR(d.states.command[4 * k + 3], w_s + n * (c.gripper_max_width - w_s), 1e-6);
      if (n > 0.05 && n < 0.95) {
        t.push_back(d.states.time[k]);
        w.push_back(n);
      }
    }
    ASSERT_GE(t.size(), 10u);
    const double n = static_cast<double>(t.size());
    double st = 0, sw = 0, stt = 0, stw = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
      st += t[i], sw += w[i], stt += t[i] * t[i], stw += t[i] * w[i];
    }
    const double slope = (n * stw - st * sw) / (n * stt - st * st);
    const double intercept = (sw - slope * st) / n;
    const double expected = c.field.reference_radius / d.ball_radius / c.field.close_time;
    // Measured: 2-4% faster than the continuous rate (the sampled loop runs slightly ahead near the
    // end of closing), residuals below 0.005.
    EXPECT_NEAR(-slope, expected, 0.06 * expected) << "radius " << d.ball_radius;
    for (std::size_t i = 0; i < t.size(); ++i) {
      EXPECT_NEAR(w[i], intercept + slope * t[i], 0.01) << "t = " << t[i];
    }
    ++checked;
  }
  EXPECT_GE(checked, 6);
}

TEST_F(Rollouts, SampleKIsWhatTheCameraSawAfterTheStepOfTickKMinus1) {
  // The image of sample k is rendered from the recorded pose of sample k, and that pose is the
  // one the arm reached by executing command k-1 for one control period.
  const GeneratorConfig& c = generator_->config();
  const dataset::ImageFormat f = generator_->image_format();
  const sim::PinholeCamera camera(c.world.camera);
  const double dt = generator_->world().control_period();
  const DemoResult& r = results_->front();
  const dataset::Demo& d = r.demo;
  cv::Mat mask, expected;
  for (std::size_t k = 1; k < d.num_samples; ++k) {
    const Eigen::Isometry3d pose = test::pose_from(&d.states.camera_pose[7 * k]);
    const Eigen::Vector3d ball(&d.states.ball_position[3 * k]);
    sim::render_sphere_mask(camera, pose.inverse() * ball, d.ball_radius, mask);
    vision::render_iconic_from_mask(mask, c.image, expected);
    cv::Mat diff;
    cv::absdiff(image_of(d, f, k), expected, diff);
    double worst = 0;
    cv::minMaxLoc(diff, nullptr, &worst);
    ASSERT_LE(worst, 1) << "sample " << k;  // the stored pose is rounded to doubles
    EXPECT_NEAR(d.states.time[k] - d.states.time[k - 1], dt, 1e-12);
    if (k < 3) continue;  // the arm accelerates from rest in the first ticks
    const Eigen::Isometry3d before = test::pose_from(&d.states.camera_pose[7 * (k - 1)]);
    const Eigen::Vector3d moved = before.linear().transpose() *
                                  (pose.translation() - before.translation());
    const Eigen::Vector3d commanded = command_velocity(d, k - 1) * dt;
    EXPECT_NEAR((moved - commanded).norm(), 0.0, 0.05 * commanded.norm() + 2e-4)
        << "sample " << k;
  }
}

TEST_F(Rollouts, LabelsAreTheCommandNormalisedByTheConfiguredLimits) {
  const GeneratorConfig& c = generator_->config();
  const auto lo = c.action_min(), hi = c.action_max();
  EXPECT_EQ(lo[3], 0.0);
  EXPECT_EQ(hi[3], 1.0);
  for (const DemoResult& r : *results_) {
    const dataset::Demo& d = r.demo;
    for (std::size_t k = 0; k < d.num_samples; ++k) {
      for (int i = 0; i < 3; ++i) {
        const double v = d.states.command[4 * k + i];
        EXPECT_NEAR(d.actions[4 * k + i], (v - lo[i]) / (hi[i] - lo[i]), 1e-6);
      }
      // The field's command itself, from the recorded pose.
      const Eigen::Vector3d camera_p_goal = test::camera_p_goal_from_states(
          c, &d.states.camera_pose[7 * k], &d.states.ball_position[3 * k], d.ball_radius);
      const ExpertCommand e = expert_command(c.field, camera_p_goal, d.ball_radius);
      EXPECT_NEAR((command_velocity(d, k) - e.velocity).norm(), 0.0, 1e-9);
      EXPECT_NEAR(d.actions[4 * k + 3], e.width_fraction, 1e-6);
    }
  }
}

TEST(DemoGenerator, ADemonstrationDependsOnItsSeedAndIndexOnly) {
  // The same demonstration from a fresh generator and from one that made others first: the bytes
  // must agree, or a dataset would depend on how demonstrations were spread over threads.
  const GeneratorConfig c = small_config();
  DemoGenerator fresh(c, panda()), used(c, panda());
  used.generate(5, 0);
  used.generate(5, 9);
  const DemoResult a = fresh.generate(5, 3), b = used.generate(5, 3);
  EXPECT_EQ(a.demo.num_samples, b.demo.num_samples);
  EXPECT_EQ(a.demo.current_images, b.demo.current_images);
  EXPECT_EQ(a.demo.actions, b.demo.actions);
  EXPECT_EQ(a.demo.states.joint_positions, b.demo.states.joint_positions);
  EXPECT_EQ(a.demo.states.camera_pose, b.demo.states.camera_pose);
  EXPECT_EQ(a.demo.states.command, b.demo.states.command);
  const DemoResult other = fresh.generate(6, 3);
  EXPECT_NE(a.demo.states.ball_position, other.demo.states.ball_position);
}

TEST(DemoGenerator, StartPointsLieOnTheRingsWithTheBallInView) {
  const GeneratorConfig c = small_config();
  DemoGenerator g(c, panda());
  const sim::PinholeCamera camera(c.world.camera);
  const int n_rings = static_cast<int>(c.rings.radii.size());
  std::vector<int> per_ring(n_rings, 0);
  for (std::uint64_t i = 0; i < 64; ++i) {
    const DemoStart s = g.sample_start(3, i);
    EXPECT_EQ(s.ring, static_cast<int>((i / c.rings.angles) % n_rings));
    ++per_ring[s.ring];
    EXPECT_GE(s.ball_radius, c.object.radius_min);
    EXPECT_LE(s.ball_radius, c.object.radius_max);
    EXPECT_NEAR(s.base_p_ball.z(), s.ball_radius, 1e-12);  // resting on the table at z = 0
    // The camera's offset from the grasp position: `height` back along the axis, the ring radius
    // across it, in the angle's slot.
    const double d = sim::grasp_distance(s.ball_radius, c.world.camera.fov_deg);
    const Eigen::Vector3d grasp = s.base_p_ball + Eigen::Vector3d(0, 0, d);
    const Eigen::Vector3d offset = s.base_T_camera.translation() - grasp;
    EXPECT_NEAR(offset.z(), s.height, 1e-9);
    EXPECT_NEAR(offset.head<2>().norm(), s.ring_radius, 1e-9);
    EXPECT_NEAR(s.ring_radius, c.rings.radii[s.ring], c.rings.radius_jitter + 1e-12);
    EXPECT_GE(s.height, c.rings.height_min);
    EXPECT_LE(s.height, c.rings.height_max);
    const double slot = 2 * std::numbers::pi / c.rings.angles;
    const double centre = slot * static_cast<double>(i % c.rings.angles);
    EXPECT_LE(std::abs(std::remainder(s.angle - centre, 2 * std::numbers::pi)),
              0.5 * c.rings.angle_jitter * slot + 1e-12);
    // Looking straight down, with the whole ball in the image.
    EXPECT_NEAR(s.base_T_camera.linear().col(2).z(), -1.0, 1e-12);
    const sim::SphereProjection p =
        sim::project_sphere(camera, s.base_T_camera.inverse() * s.base_p_ball, s.ball_radius);
    EXPECT_TRUE(p.fully_in_view);
  }
  for (int ring = 0; ring < n_rings; ++ring) EXPECT_EQ(per_ring[ring], 64 / n_rings);
}

// The share of the object the open fingers hide at a demonstration's start: from the coverage of
// the world's mask without the hand and with it, the arm at the recorded first joint positions.
double hidden_at_start(const GeneratorConfig& c, const DemoResult& r) {
  double covered[2] = {0, 0};
  for (const bool hand : {false, true}) {
    sim::WorldConfig w = c.world;
    w.hand_in_view = hand;
    sim::SceneConfig scene;
    scene.object = r.start.object;
    scene.base_R_object = r.start.base_R_object;
    scene.path = sim::ObjectPath::fixed(r.start.base_p_ball);
    sim::World world(panda(), w, scene);
    world.set_camera_reach(r.start.camera_reach);
    world.set_finger_width(c.gripper_max_width);
    const std::vector<double>& q = r.demo.states.joint_positions;
    world.reset(Eigen::Map<const Eigen::VectorXd>(q.data(), 7));
    cv::Mat mask;
    world.render_object_mask(mask);
    covered[hand ? 1 : 0] = cv::sum(mask)[0];
  }
  return 1.0 - covered[1] / covered[0];
}

TEST(DemoGenerator, WithTheHandInViewEveryStartSeesMostOfTheObject) {
  GeneratorConfig c = small_config();
  c.bracket_reach = GeneratorConfig::kCellBracket;
  c.world.camera.resolution = 96;
  c.image.size = 96;
  int hidden_without = 0;
  for (const bool hand : {false, true}) {
    c.world.hand_in_view = hand;
    DemoGenerator g(c, panda());
    for (std::uint64_t i = 0; i < 48; ++i) {
      const DemoResult r = g.generate(5, i);
      const double hidden = hidden_at_start(c, r);
      if (hand) {
        EXPECT_LE(hidden, 1.0 - c.start_visible_min + 1e-9) << "demonstration " << i;
      } else if (hidden > 1.0 - c.start_visible_min) {
        ++hidden_without;
      }
    }
  }
  // Without the rule some starts on the outer rings have the object behind a finger.
  EXPECT_GT(hidden_without, 0);
}

TEST(DemoGenerator, ResamplesStartsThatWouldLoseTheBallAndRefusesImpossibleRings) {
  GeneratorConfig c = small_config();
  c.rings.radii = {0.25};  // needs a high start to keep the ball in the 70 deg view
  c.rings.height_min = 0.05;
  c.rings.height_max = 0.45;
  DemoGenerator g(c, panda());
  int resampled = 0;
  for (std::uint64_t i = 0; i < 8; ++i) resampled += g.sample_start(1, i).attempts > 1 ? 1 : 0;
  EXPECT_GT(resampled, 0);
  c.rings.height_max = 0.06;  // never in view from there
  c.max_start_attempts = 20;
  DemoGenerator impossible(c, panda());
  EXPECT_THROW(impossible.generate(1, 0), Error);
}

TEST(DemoGenerator, RecoveryStartsLieNearTheGoalSomePastItAndTheirLabelsPointBack) {
  GeneratorConfig c = small_config();
  c.recovery.fraction = 0.5;
  DemoGenerator g(c, panda());
  const sim::PinholeCamera camera(c.world.camera);
  int recovery = 0, past = 0;
  for (std::uint64_t i = 0; i < 64; ++i) {
    const DemoStart s = g.sample_start(5, i);
    if (!s.recovery) {
      EXPECT_GE(s.height, c.rings.height_min);  // ring starts are unchanged
      continue;
    }
    ++recovery;
    EXPECT_EQ(s.ring, -1);
    const double d = sim::grasp_distance(s.ball_radius, c.world.camera.fov_deg);
    EXPECT_GE(s.height, c.recovery.height_min * d - 1e-12);
    EXPECT_LE(s.height, c.recovery.height_max * d + 1e-12);
    EXPECT_LE(s.ring_radius, c.recovery.radius_max * d + 1e-12);
    EXPECT_TRUE(sim::project_sphere(camera, s.base_T_camera.inverse() * s.base_p_ball,
                                    s.ball_radius)
                    .fully_in_view);
    if (s.height < 0) ++past;
  }
  // Binomial(64, 0.5): 16..48 holds with probability 1 - 1e-4; the draws are fixed by the seed.
  EXPECT_GT(recovery, 16);
  EXPECT_LT(recovery, 48);
  EXPECT_GT(past, 0);

  // Which demonstrations are recovery starts does not move the ring starts' draws.
  GeneratorConfig rings_only = c;
  rings_only.recovery.fraction = 0.0;
  DemoGenerator h(rings_only, panda());
  for (std::uint64_t i = 0; i < 16; ++i) {
    const DemoStart a = g.sample_start(5, i), b = h.sample_start(5, i);
    if (!a.recovery) {
      EXPECT_EQ(a.base_T_camera.matrix(), b.base_T_camera.matrix());
    }
  }

  // A start past the goal: the first command moves the camera back (+z is toward the ball).
  bool checked = false;
  for (std::uint64_t i = 0; i < 64 && !checked; ++i) {
    const DemoStart s = g.sample_start(5, i);
    if (!s.recovery || s.height > -0.1 * sim::grasp_distance(s.ball_radius, c.world.camera.fov_deg)) {
      continue;
    }
    const DemoResult r = g.generate(5, i);
    ASSERT_TRUE(r.converged);
    EXPECT_LT(r.final_error, c.goal_tolerance);
    EXPECT_LT(command_velocity(r.demo, 0).z(), 0.0);
    checked = true;
  }
  EXPECT_TRUE(checked);
}

TEST(DemoGenerator, PaperLiteralDemonstrationsLastTheirFixedDuration) {
  GeneratorConfig c = small_config();
  c.mode = ExpertMode::PaperLiteral;
  c.paper_literal_duration = 1.6;
  DemoGenerator g(c, panda());
  const DemoResult r = g.generate(2, 1);
  const int ticks = static_cast<int>(std::ceil(1.6 / g.world().control_period() - 1e-9));
  EXPECT_EQ(r.demo.num_samples, static_cast<std::size_t>(ticks + c.goal_ticks));
  // Eq. 3 over the whole duration: the width label falls by the same step every tick.
  const double step = g.world().control_period() / 1.6;
  for (int k = 0; k < ticks; ++k) EXPECT_NEAR(r.demo.actions[4 * k + 3], 1.0 - k * step, 1e-6);
  EXPECT_EQ(r.demo.actions[4 * ticks + 3], 0.0f);
}

TEST(DemoGenerator, RecordsRgbImagesWithThreeEqualChannels) {
  GeneratorConfig c = small_config();
  c.image.channels = 3;
  DemoGenerator g(c, panda());
  const DemoResult r = g.generate(0, 0);
  const dataset::ImageFormat f = g.image_format();
  EXPECT_EQ(f.channels, 3);
  ASSERT_EQ(r.demo.current_images.size(), r.demo.num_samples * f.bytes());
  for (std::size_t i = 0; i < r.demo.current_images.size(); i += 3) {
    ASSERT_EQ(r.demo.current_images[i], r.demo.current_images[i + 1]);
    ASSERT_EQ(r.demo.current_images[i], r.demo.current_images[i + 2]);
  }
  EXPECT_EQ(0, std::memcmp(r.demo.target_image.data(), g.target_image().data, f.bytes()));
}

TEST(DemoGenerator, NoisyDetectionsChangeImagesButNeverLabels) {
  GeneratorConfig c = small_config();
  const DemoResult exact = DemoGenerator(c, panda()).generate(4, 2);
  c.noise = vision::DetectionNoiseConfig{.centre_jitter_px = 0.5, .size_jitter = 0.02};
  const DemoResult noisy = DemoGenerator(c, panda()).generate(4, 2);
  EXPECT_EQ(noisy.noisy_frames, static_cast<int>(noisy.demo.num_samples));
  EXPECT_NE(exact.demo.current_images, noisy.demo.current_images);
  // Labels and motion come from the ground truth: identical.
  EXPECT_EQ(exact.demo.actions, noisy.demo.actions);
  EXPECT_EQ(exact.demo.states.camera_pose, noisy.demo.states.camera_pose);
}

TEST(DemoGenerator, AFovRangeDrawsEachDemonstrationsCameraAndEndsAtItsTargetDisc) {
  GeneratorConfig c = small_config();
  const DemoStart fixed = DemoGenerator(c, panda()).sample_start(5, 3);
  EXPECT_EQ(fixed.fov_deg, 70.0);
  c.fov_range_deg = {60.0, 140.0};
  DemoGenerator generator(c, panda());
  // The FOV comes from a stream of its own: the object and the ring are those of the fixed run.
  const DemoStart drawn = generator.sample_start(5, 3);
  EXPECT_EQ(drawn.base_p_ball, fixed.base_p_ball);
  EXPECT_EQ(drawn.ring, fixed.ring);
  double lo = 180, hi = 0;
  const dataset::ImageFormat f = generator.image_format();
  const vision::Circle target = vision::target_circle(f.width, c.world.target);
  for (std::uint64_t i = 0; i < 6; ++i) {
    const DemoResult r = generator.generate(5, i);
    const double fov = r.start.fov_deg;
    EXPECT_GE(fov, 60.0);
    EXPECT_LE(fov, 140.0);
    lo = std::min(lo, fov);
    hi = std::max(hi, fov);
    // The stopping distance belongs to the drawn camera: a wider FOV stops closer.
    EXPECT_NEAR(r.start.grasp_distance,
                sim::grasp_distance(r.start.ball_radius, fov, c.world.target), 1e-9);
    ASSERT_TRUE(r.converged) << i;
    const auto last = vision::circle_from_mask(image_of(r.demo, f, r.demo.num_samples - 1));
    ASSERT_TRUE(last.has_value());
    EXPECT_NEAR(last->radius, target.radius, 0.15) << "fov " << fov;
  }
  EXPECT_GT(hi - lo, 20.0) << "the FOV varies between demonstrations";
  c.fov_range_deg = {10.0, 50.0};
  EXPECT_THROW(c.validate(), ConfigError);
  c.fov_range_deg = {100.0, 60.0};
  EXPECT_THROW(c.validate(), ConfigError);
}

// Per-camera targets: one camera mount for every lens. The stopping distance is the reference
// camera's whatever FOV was drawn, and each demonstration records (and ends at) its own camera's
// image of the object there, a disc that shrinks as the FOV widens.
TEST(DemoGenerator, PerCameraTargetsKeepOneStoppingDistanceAndEndAtEachCamerasDisc) {
  GeneratorConfig c = small_config();
  c.fov_range_deg = {60.0, 140.0};
  c.per_camera_target = true;
  DemoGenerator generator(c, panda());
  const dataset::ImageFormat f = generator.image_format();
  double smallest = 1.0, largest = 0.0;
  for (std::uint64_t i = 0; i < 6; ++i) {
    const DemoResult r = generator.generate(5, i);
    const double fov = r.start.fov_deg;
    const vision::TargetImageConfig own = vision::target_for_camera(c.world.target, 70.0, fov);
    EXPECT_EQ(c.target_at(fov).radius_fraction, own.radius_fraction);
    EXPECT_NEAR(r.start.grasp_distance,
                sim::grasp_distance(r.start.ball_radius, 70.0, c.world.target), 1e-9)
        << "fov " << fov << ": the mount of the 70 deg camera";
    const cv::Mat expected = vision::target_image(c.image, own);
    EXPECT_EQ(r.demo.target_image,
              std::vector<std::uint8_t>(expected.data, expected.data + f.bytes()));
    ASSERT_TRUE(r.converged) << i;
    const auto last = vision::circle_from_mask(image_of(r.demo, f, r.demo.num_samples - 1));
    ASSERT_TRUE(last.has_value());
    EXPECT_NEAR(last->radius, own.radius_fraction * f.width, 0.2) << "fov " << fov;
    smallest = std::min(smallest, own.radius_fraction);
    largest = std::max(largest, own.radius_fraction);
  }
  EXPECT_GT(largest / smallest, 1.5) << "the targets differ between demonstrations";
  // A range whose narrow end would need a disc larger than the image.
  c.fov_range_deg = {20.0, 60.0};
  try {
    c.validate();
    ADD_FAILURE() << "a 20 deg per-camera target accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("per_camera_target"), std::string::npos) << e.what();
  }
}

// With turn_hand the expert turns a box's closing direction to its grasp axis, and the fifth
// label is its yaw rate: a function of the grasp axis the recorded camera pose sees.
TEST(DemoGenerator, TurningTheHandLabelsTheYawRateOfTheGraspAxisTheCameraSees) {
  GeneratorConfig config = small_config();
  config.object.shapes = {sim::ObjectShape::Kind::Box};
  config.turn_hand = true;
  config.image.shape = vision::IconicShape::Ellipse;
  DemoGenerator generator(config, panda());
  int turned = 0;
  for (std::uint64_t i = 0; i < 6; ++i) {
    const DemoResult r = generator.generate(21, i);
    ASSERT_TRUE(r.converged) << "demo " << i;
    const dataset::Demo& d = r.demo;
    ASSERT_EQ(d.yaw_actions.size(), d.num_samples);
    // A box nearer square than the ellipse's threshold is drawn as a disc: no turn is labelled.
    const Eigen::Vector3d& h = r.start.object.half_extents;
    const bool shows = std::max(h.x(), h.y()) >= config.image.min_elongation * std::min(h.x(), h.y());
    double largest = 0.0, last_angle = 0.0;
    for (std::size_t k = 0; k < d.num_samples; ++k) {
      const Eigen::Isometry3d base_T_camera = test::pose_from(&d.states.camera_pose[7 * k]);
      const Eigen::Matrix3d camera_R_object = base_T_camera.linear().transpose() * r.start.base_R_object;
      const double angle = sim::grasp_axis_angle(r.start.object, camera_R_object).value_or(0.0);
      const double rate = (2.0 * d.yaw_actions[k] - 1.0) * config.yaw_rate_limit;
      EXPECT_NEAR(rate, shows ? expert_yaw_rate(angle, config.hand_turn) : 0.0, 1e-5) << i << ":" << k;
      largest = std::max(largest, std::abs(rate));
      last_angle = angle;
    }
    if (shows) {
      EXPECT_LE(std::abs(last_angle), config.hand_turn.aligned) << "lined up, demo " << i;
    }
    turned += largest > 0.3 ? 1 : 0;
  }
  EXPECT_GE(turned, 3) << "boxes at random yaw: most demonstrations turn";
  // A disc cannot show the grasp axis: turn_hand without the ellipse is refused.
  GeneratorConfig disc = config;
  disc.image.shape = vision::IconicShape::Disc;
  EXPECT_THROW(disc.validate(), ConfigError);
  // Without turn_hand: no yaw labels.
  DemoGenerator plain(small_config(), panda());
  EXPECT_TRUE(plain.generate(21, 0).demo.yaw_actions.empty());
}

// A tall can is grasped a fixed depth below its lid, not at its centre (where the palm would
// land on the lid): at the end of each demonstration the TCP is sim::kGraspDepthBelowTop under
// the top.
TEST(DemoGenerator, ATallCanIsGraspedAFixedDepthBelowItsTop) {
  GeneratorConfig config = small_config();
  config.object.shapes = {sim::ObjectShape::Kind::Cylinder};
  DemoGenerator generator(config, panda());
  int tall = 0;
  for (std::uint64_t i = 0; i < 8; ++i) {
    const DemoResult r = generator.generate(5, i);
    ASSERT_TRUE(r.converged) << "demo " << i;
    const dataset::Demo& d = r.demo;
    const std::size_t last = d.num_samples - 1;
    const Eigen::Isometry3d base_T_tcp = test::pose_from(&d.states.tcp_pose[7 * last]);
    const Eigen::Vector3d centre(&d.states.ball_position[3 * last]);
    const Eigen::Vector3d object_p_tcp =
        r.start.base_R_object.transpose() * (base_T_tcp.translation() - centre);
    const double h = r.start.object.half_extents.z();
    const double expected = std::max(0.0, h - sim::kGraspDepthBelowTop);
    EXPECT_NEAR(object_p_tcp.z(), expected, 0.004) << "demo " << i << ", can half height " << h;
    EXPECT_NEAR(object_p_tcp.head<2>().norm(), 0.0, 0.004) << "demo " << i;
    tall += h - sim::kGraspDepthBelowTop > 0.008;
  }
  EXPECT_GE(tall, 3) << "cans 2-3 radii tall: most are taller than twice the depth";
}

TEST(DemoGenerator, RejectsABadConfiguration) {
  GeneratorConfig c = small_config();
  c.object.radius_min = 0.05;
  c.object.radius_max = 0.02;
  EXPECT_THROW(DemoGenerator(c, panda()), ConfigError);
}

TEST(PoseToArray, UsesXyzThenQuaternionWithNonNegativeW) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(0.1, 0.2, 0.3);
  const auto a = pose_to_array(pose);
  EXPECT_DOUBLE_EQ(a[0], 0.1);
  EXPECT_DOUBLE_EQ(a[2], 0.3);
  EXPECT_NEAR(std::abs(a[3]), 1.0, 1e-12);  // qx
  EXPECT_GE(a[6], 0.0);
  const Eigen::Isometry3d back = test::pose_from(a.data());
  for (int r = 0; r < 3; ++r) {
    EXPECT_NEAR(back.translation()[r], pose.translation()[r], 1e-12);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(back.linear()(r, c), pose.linear()(r, c), 1e-12);
  }
}

}  // namespace
}  // namespace seegrasp::expert
