#include "seegrasp/sim/hand_view.hpp"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/sim/panda.hpp"
#include "seegrasp/sim/world.hpp"

namespace seegrasp::sim {
namespace {

const RobotDescription& panda_description() {
  static const RobotDescription d = panda::load();
  return d;
}

// A camera on the cell's bracket, 95 mm behind the TCP, the fingers open at `width`.
World bracket_world(double width, bool hand_in_view) {
  WorldConfig config;
  config.camera = {.fov_deg = 70.0, .resolution = 224};
  config.hand_in_view = hand_in_view;
  World world(panda_description(), config);
  world.set_camera_reach(0.095);
  world.set_finger_width(width);
  world.reset();
  return world;
}

TEST(HandView, FingerBoxesStandAtTheOpening) {
  const World world = bracket_world(0.06, true);
  const std::vector<VisibleBody> hand = world.visible_hand();
  ASSERT_EQ(hand.size(), 4u);  // each finger: its body and its pad
  const Eigen::Isometry3d camera_T_base = world.base_T_camera().inverse();
  double inner = 1e9;
  for (const VisibleBody& b : hand) {
    ASSERT_EQ(b.shape, VisibleBody::Shape::Box);
    // The box's face nearest the hand's axis (the camera's y = the fingers' opening direction).
    const Eigen::Vector3d c = camera_T_base * b.base_T_body.translation();
    inner = std::min(inner, std::abs(c.y()) - b.half_extents.y());
  }
  EXPECT_NEAR(inner, 0.03, 1e-6);  // the pads' inner faces at +-width/2
}

TEST(HandView, FingersAppearWhereTheyProject) {
  const World world = bracket_world(0.08, true);
  ColorScene scene;
  scene.table.pivot = {0.5, 0.0, 0.0};
  scene.table_look.pattern = TableLook::Pattern::Plain;
  scene.table_look.material.albedo = {0.6, 0.6, 0.6};
  scene.sensor = {.supersampling = 1};
  ColorRenderer renderer;
  Rng rng(1);
  cv::Mat without, with;
  renderer.render(world.camera(), world.base_T_camera(), scene, rng, without);
  for (const VisibleBody& b : world.visible_hand()) scene.bodies.push_back(b);
  renderer.render(world.camera(), world.base_T_camera(), scene, rng, with);
  const Eigen::Isometry3d camera_T_base = world.base_T_camera().inverse();
  int in_view = 0;
  for (const VisibleBody& b : world.visible_hand()) {
    // The middle of the box's face toward the camera.
    Eigen::Vector3d c = camera_T_base * b.base_T_body.translation();
    c.z() -= b.half_extents.z();
    const std::optional<cv::Point2d> px = world.camera().project(c);
    ASSERT_TRUE(px);
    const int col = static_cast<int>(std::lround(px->x)), row = static_cast<int>(std::lround(px->y));
    if (col < 0 || row < 0 || col >= 224 || row >= 224) continue;
    ++in_view;
    // The bright table there without the hand, a dark finger with it.
    EXPECT_GT(without.at<cv::Vec3b>(row, col)[1], 150) << row << "," << col;
    EXPECT_LT(with.at<cv::Vec3b>(row, col)[1], 90) << row << "," << col;
  }
  EXPECT_GE(in_view, 2);  // at 80 mm open, 95 mm behind the TCP, both pads are in view
  // The image centre (the object's place) stays clear.
  EXPECT_EQ(with.at<cv::Vec3b>(112, 112), without.at<cv::Vec3b>(112, 112));
}

TEST(HandView, AFingerHidesWhatIsBehindItNotWhatIsInFront) {
  const World world = bracket_world(0.08, true);
  const Eigen::Isometry3d camera_T_base = world.base_T_camera().inverse();
  const std::vector<VisibleBody> hand = world.visible_hand();
  // The ray through a pad's centre.
  const VisibleBody& pad = hand[1];
  const Eigen::Vector3d ray = (camera_T_base * pad.base_T_body.translation()).normalized();
  const std::optional<cv::Point2d> px = world.camera().project(ray);
  ASSERT_TRUE(px);
  const int col = static_cast<int>(std::lround(px->x)), row = static_cast<int>(std::lround(px->y));
  ASSERT_TRUE(col >= 0 && row >= 0 && col < 224 && row < 224);
  // A ball of `radius` at `depth` along the pad's ray, shifted by `dx` (m) along the camera's x.
  const auto mask_of = [&](double depth, double radius, double dx, bool occlude) {
    const ObjectShape ball = ObjectShape::sphere(radius);
    Eigen::Isometry3d camera_T_ball = Eigen::Isometry3d::Identity();
    camera_T_ball.translation() = depth / ray.z() * ray + Eigen::Vector3d(dx, 0, 0);
    cv::Mat mask;
    render_object_mask(world.camera(), ball, camera_T_ball, mask);
    if (occlude) {
      occlude_mask(world.camera(), world.base_T_camera(),
                   visible_body(ball, world.base_T_camera() * camera_T_ball), hand, mask);
    }
    return mask;
  };
  // A ball 35 cm away right behind the pad: all of it hidden.
  const cv::Mat plain = mask_of(0.35, 0.03, 0.0, false), hidden = mask_of(0.35, 0.03, 0.0, true);
  EXPECT_EQ(plain.at<std::uint8_t>(row, col), 255);
  EXPECT_GT(cv::countNonZero(plain), 500);
  EXPECT_EQ(cv::countNonZero(hidden), 0);
  // Shifted sideways out from behind the finger: hidden only where the finger is.
  const cv::Mat side = mask_of(0.35, 0.03, 0.07, false), side_hidden = mask_of(0.35, 0.03, 0.07, true);
  EXPECT_LT(cv::countNonZero(side_hidden), cv::countNonZero(side));
  EXPECT_GT(cv::countNonZero(side_hidden), cv::countNonZero(side) / 4);
  // A small ball between the camera and the pad: nothing hides it.
  const cv::Mat near_plain = mask_of(0.03, 0.004, 0.0, false),
                near_hidden = mask_of(0.03, 0.004, 0.0, true);
  EXPECT_EQ(cv::norm(near_plain, near_hidden, cv::NORM_INF), 0.0);
}

TEST(HandView, WorldMaskLosesWhatTheFingersHide) {
  // The same object behind a pad, seen by a world with and without the hand in view.
  Eigen::Vector3d base_p_ball;
  {
    const World w = bracket_world(0.08, true);
    const Eigen::Isometry3d camera_T_base = w.base_T_camera().inverse();
    const Eigen::Vector3d ray =
        (camera_T_base * w.visible_hand()[1].base_T_body.translation()).normalized();
    base_p_ball = w.base_T_camera() * (0.3 / ray.z() * ray);
  }
  int covered[2] = {0, 0};
  for (const bool in_view : {false, true}) {
    WorldConfig config;
    config.camera = {.fov_deg = 70.0, .resolution = 224};
    config.hand_in_view = in_view;
    SceneConfig scene;
    scene.object = ObjectShape::sphere(0.03);
    scene.path = ObjectPath::fixed(base_p_ball);
    World world(panda_description(), config, scene);
    world.set_camera_reach(0.095);
    world.set_finger_width(0.08);
    world.reset();
    cv::Mat mask;
    world.render_object_mask(mask);
    covered[in_view ? 1 : 0] = cv::countNonZero(mask);
  }
  EXPECT_GT(covered[0], 0);
  EXPECT_LT(covered[1], covered[0]);
}

TEST(HandView, RejectsAMaskOfAnotherSize) {
  const World world = bracket_world(0.08, true);
  cv::Mat mask(10, 10, CV_8UC1, cv::Scalar(255));
  EXPECT_THROW(occlude_mask(world.camera(), world.base_T_camera(),
                            visible_body(ObjectShape::sphere(0.03), Eigen::Isometry3d::Identity()),
                            world.visible_hand(), mask),
               ConfigError);
}

}  // namespace
}  // namespace seegrasp::sim
