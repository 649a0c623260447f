#include "seegrasp/eval/perception.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include "seegrasp/core/error.hpp"
#include "seegrasp/eval/camera_source.hpp"
#include "seegrasp/eval/evaluation.hpp"
#include "seegrasp/sim/panda.hpp"
#include "seegrasp/sim/sphere_renderer.hpp"
#include "seegrasp/sim/world.hpp"

// The perception stage alone, on poses given directly (no simulated arm): the exact path is
// the old one, the colour camera with the HSV detector finds the ball where its silhouette is,
// noise acts, and everything follows from (configuration, seed, index). Then the stage as the
// episode runner's observation source, in short closed-loop episodes.
namespace seegrasp::eval {
namespace {

const sim::PinholeCamera& camera() {
  static const sim::PinholeCamera c({.fov_deg = 70.0, .resolution = 96});
  return c;
}

constexpr double kRadius = 0.03;
const Eigen::Vector3d kBall(0.45, 0.02, kRadius);

sim::VisibleBody ball_at(const Eigen::Vector3d& p) {
  sim::VisibleBody b;
  b.half_extents.setConstant(kRadius);
  b.base_T_body.translation() = p;
  return b;
}

Eigen::Isometry3d camera_at(double dx, double dy, double height) {
  return sim::camera_pose_looking_along(kBall + Eigen::Vector3d(dx, dy, height), {0, 0, -1},
                                        {0, -1, 0});
}

cv::Mat exact_mask(const Eigen::Isometry3d& base_T_camera) {
  cv::Mat mask;
  sim::render_sphere_mask(camera(), base_T_camera.inverse() * kBall, kRadius, mask);
  return mask;
}

TEST(Perception, TheExactPathIsTheMasksObservation) {
  Perception p({}, 1);
  p.begin_episode(0, {}, ball_at(kBall));
  const Eigen::Isometry3d pose = camera_at(0.02, -0.01, 0.2);
  const cv::Mat mask = exact_mask(pose);
  const control::Observation o =
      p.observe(camera(), pose, Eigen::Isometry3d(Eigen::Translation3d(kBall)), mask);
  const control::Observation old = control::Observation::from_mask(mask, vision::MaskEncoding::Coverage);
  ASSERT_EQ(o.kind(), control::Observation::Kind::Circle);
  EXPECT_EQ(o.circle().centre, old.circle().centre);
  EXPECT_EQ(o.circle().radius, old.circle().radius);
  EXPECT_EQ(o.source_size(), old.source_size());
  EXPECT_EQ(p.last_image().data, mask.data);
  // Out of view: no detection.
  const Eigen::Isometry3d away = camera_at(0.5, 0.0, 0.2);
  EXPECT_EQ(p.observe(camera(), away, Eigen::Isometry3d(Eigen::Translation3d(kBall)),
                      exact_mask(away)).kind(),
            control::Observation::Kind::None);
}

TEST(Perception, TheColourCameraAndHsvFindTheBallWhereItsSilhouetteIs) {
  PerceptionConfig c;
  c.camera = CameraKind::Rgb;
  c.detector = vision::parse_detector_spec("hsv", "t");
  c.appearance.distractors_min = 2;
  c.appearance.distractors_max = 4;
  c.appearance.vary_lighting = true;
  Perception p(c, 7);
  int close = 0;
  for (std::uint64_t i = 0; i < 10; ++i) {
    p.begin_episode(i, {}, ball_at(kBall));
    EXPECT_GE(p.scene().bodies.size(), 3u);
    const Eigen::Isometry3d pose = camera_at(0.01 * static_cast<double>(i % 3), -0.01, 0.15 + 0.01 * i);
    const cv::Mat mask = exact_mask(pose);
    const control::Observation o =
        p.observe(camera(), pose, Eigen::Isometry3d(Eigen::Translation3d(kBall)), mask);
    ASSERT_EQ(o.kind(), control::Observation::Kind::Circle) << i;
    EXPECT_EQ(p.last_image().type(), CV_8UC3);
    const auto truth = vision::circle_from_mask(mask);
    ASSERT_TRUE(truth);
    close += cv::norm(o.circle().centre - truth->centre) < 1.5 &&
             std::abs(o.circle().radius - truth->radius) < 1.5;
  }
  EXPECT_GE(close, 9);
}

TEST(Perception, TheColourCameraDrawsNeighboursWherePhysicsPutsThem) {
  PerceptionConfig c;
  c.camera = CameraKind::Rgb;
  c.detector = vision::parse_detector_spec("hsv", "t");
  Perception p(c, 3);
  p.begin_episode(0, {}, ball_at(kBall));
  sim::VisibleBody box;
  box.shape = sim::VisibleBody::Shape::Box;
  box.half_extents = {0.02, 0.02, 0.02};
  box.base_T_body.translation() = kBall + Eigen::Vector3d(0.07, 0, -0.01);
  p.add_neighbours({box});
  ASSERT_EQ(p.scene().bodies.size(), 2u);
  const Eigen::Isometry3d pose = camera_at(0.0, 0.0, 0.25);
  const cv::Mat mask = exact_mask(pose);
  const Eigen::Isometry3d target{Eigen::Translation3d(kBall)};
  const auto pixel_of = [&](const Eigen::Vector3d& base_p) {
    const std::optional<cv::Point2d> uv = camera().project(pose.inverse() * base_p);
    EXPECT_TRUE(uv.has_value());
    return uv ? cv::Point(static_cast<int>(uv->x), static_cast<int>(uv->y)) : cv::Point(0, 0);
  };
  const Eigen::Vector3d box_top = box.base_T_body.translation() + Eigen::Vector3d(0, 0, 0.02);
  (void)p.observe(camera(), pose, target, mask);
  const cv::Vec3b on_box = p.last_image().at<cv::Vec3b>(pixel_of(box_top));
  // Pushed 4 cm away: the pixel that showed it shows the table now.
  Eigen::Isometry3d moved = box.base_T_body;
  moved.translation() += Eigen::Vector3d(0.0, 0.04, 0.0);
  p.move_neighbours({moved});
  (void)p.observe(camera(), pose, target, mask);
  const cv::Vec3b after = p.last_image().at<cv::Vec3b>(pixel_of(box_top));
  EXPECT_GT(cv::norm(cv::Vec3d(on_box) - cv::Vec3d(after)), 20.0);
  EXPECT_EQ(p.scene().bodies[1].base_T_body.translation(), moved.translation());
  // One pose per neighbour.
  EXPECT_THROW(p.move_neighbours({}), ConfigError);
}

TEST(Perception, NoiseActsAndEveryThingFollowsFromSeedAndIndex) {
  PerceptionConfig c;
  c.camera = CameraKind::Rgb;
  c.detector = vision::parse_detector_spec("hsv", "t");
  c.appearance.sensor.read_noise = 0.01;
  c.noise = vision::parse_detection_noise("centre_jitter_px=2,dropout_rate=0.3", "t");
  const Eigen::Isometry3d pose = camera_at(0.01, 0.0, 0.18);
  const cv::Mat mask = exact_mask(pose);
  const Eigen::Isometry3d target{Eigen::Translation3d(kBall)};
  const auto run = [&](std::uint64_t seed, std::uint64_t index) {
    Perception p(c, seed);
    p.begin_episode(index, {}, ball_at(kBall));
    std::vector<double> xs;
    int dropped = 0;
    for (int k = 0; k < 40; ++k) {
      const control::Observation o = p.observe(camera(), pose, target, mask);
      if (o.kind() == control::Observation::Kind::Circle) {
        xs.push_back(o.circle().centre.x);
      } else {
        ++dropped;
      }
    }
    return std::pair{xs, dropped};
  };
  const auto a = run(3, 5), b = run(3, 5), other = run(3, 6);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, other);
  EXPECT_GT(a.second, 4);   // ~12 of 40 dropped
  EXPECT_LT(a.second, 22);
  double sum = 0, sq = 0;
  for (double x : a.first) sum += x, sq += x * x;
  const double mean = sum / a.first.size();
  EXPECT_GT(std::sqrt(sq / a.first.size() - mean * mean), 1.0);  // the 2 px jitter
}

TEST(Perception, RefusesAnImageDetectorOnTheExactCamera) {
  PerceptionConfig c;
  c.detector = vision::parse_detector_spec("hsv:1,2,3,4", "t");
  EXPECT_THROW(Perception(c, 1), ConfigError);
  c.camera = CameraKind::Rgb;
  c.detector = vision::parse_detector_spec("onnx:/nonexistent.onnx", "t");
  EXPECT_THROW(Perception(c, 1), FileError);
  EXPECT_THROW(parse_camera("infrared", "--camera"), ConfigError);
  EXPECT_EQ(camera_name(parse_camera("rgb", "--camera")), "rgb");
}

// The closed loop through the stage: IBVS (which sees only its observation) must grasp through
// the colour camera and the HSV detector among distractors, and fail when every detection drops.
EvalConfig ibvs_episodes(int episodes) {
  EvalConfig c;
  c.controller = ControllerKind::Ibvs;
  c.episodes = episodes;
  c.seed = 11;
  c.threads = 1;
  c.image_size = 64;
  c.max_time_s = 6.0;
  return c;
}

TEST(CameraSource, WithoutNoiseTheExactDetectorSeesTheExactMasksObservation) {
  const sim::RobotDescription robot = sim::panda::load();
  const sim::World world(robot, {.camera = {.fov_deg = 70.0, .resolution = 64}});
  ExactMaskSource exact;
  CameraSource staged({}, 3);
  exact.begin_episode(0);
  staged.begin_episode(0);
  const control::Observation a = exact.observe(world), b = staged.observe(world);
  ASSERT_EQ(a.kind(), control::Observation::Kind::Circle) << "the default ball is in view";
  ASSERT_EQ(b.kind(), a.kind());
  EXPECT_EQ(b.circle().centre, a.circle().centre);
  EXPECT_EQ(b.circle().radius, a.circle().radius);
  // The colour camera draws the world's object where its silhouette is.
  PerceptionConfig rgb;
  rgb.camera = CameraKind::Rgb;
  rgb.detector = vision::parse_detector_spec("hsv", "t");
  CameraSource colour(rgb, 3);
  colour.begin_episode(0);
  const control::Observation c = colour.observe(world);
  ASSERT_EQ(c.kind(), control::Observation::Kind::Circle);
  EXPECT_EQ(colour.last_image().type(), CV_8UC3);
  EXPECT_EQ(colour.last_image().rows, 64);
  EXPECT_LT(cv::norm(c.circle().centre - a.circle().centre), 1.0);
  EXPECT_NEAR(c.circle().radius, a.circle().radius, 1.0);
}

TEST(CameraSource, IbvsGraspsThroughTheColourCameraAmongDistractors) {
  EvalConfig c = ibvs_episodes(2);
  c.perception.camera = CameraKind::Rgb;
  c.perception.detector = vision::parse_detector_spec("hsv", "t");
  c.perception.appearance.distractors_min = 2;
  c.perception.appearance.distractors_max = 4;
  c.perception.appearance.vary_lighting = true;
  const Evaluation e = evaluate(c);
  for (const EpisodeResult& r : e.episodes) {
    EXPECT_EQ(r.outcome, Outcome::Lifted) << to_string(r.outcome);
  }
  // Per-episode streams: the same episodes whatever the thread count.
  c.threads = 2;
  const Evaluation twice = evaluate(c);
  ASSERT_EQ(twice.episodes.size(), e.episodes.size());
  for (std::size_t i = 0; i < e.episodes.size(); ++i) {
    EXPECT_EQ(twice.episodes[i].outcome, e.episodes[i].outcome);
    EXPECT_EQ(twice.episodes[i].camera_final_error, e.episodes[i].camera_final_error);
  }
}

// At a wide FOV a camera as small as the network's input sees a distant ball as a pixel or two,
// which the HSV detector does not find; a larger camera is detected at its own resolution and the
// detection cropped and scaled to the input, as on a robot.
TEST(CameraSource, AWideCameraNeedsItsOwnResolutionToFindADistantBall) {
  EvalConfig c = ibvs_episodes(1);
  c.fov_deg = 135.0;
  c.perception.camera = CameraKind::Rgb;
  c.perception.detector = vision::parse_detector_spec("hsv", "t");
  const Evaluation small = evaluate(c);
  EXPECT_EQ(small.episodes[0].outcome, Outcome::LostTarget) << to_string(small.episodes[0].outcome);
  c.camera_resolution = 256;
  const expert::GeneratorConfig g = sampling_config(c, 64);
  EXPECT_EQ(g.world.camera.resolution, 256);
  EXPECT_EQ(g.image.size, 64);
  const Evaluation large = evaluate(c);
  EXPECT_EQ(large.episodes[0].outcome, Outcome::Lifted) << to_string(large.episodes[0].outcome);
  EXPECT_NE(to_json(large).find("\"camera_resolution\": 256"), std::string::npos);
  c.camera_resolution = 4;
  EXPECT_THROW(c.validate(), ConfigError);
}

TEST(CameraSource, NoiseReachesTheBaselines) {
  EvalConfig c = ibvs_episodes(1);
  c.max_time_s = 3.0;
  c.perception.noise = vision::parse_detection_noise("dropout_rate=1", "t");
  const Evaluation blind = evaluate(c);
  EXPECT_FALSE(blind.episodes[0].success) << to_string(blind.episodes[0].outcome);
  c.perception.noise_scale = 0.0;  // the sweep's zero point: no noise left
  EXPECT_TRUE(evaluate(c).episodes[0].success);
  EXPECT_EQ(sweep_value(c, "noise_scale"), 0.0);
  EXPECT_THROW(sweep_value(c, "humidity"), ConfigError);
}

}  // namespace
}  // namespace seegrasp::eval
