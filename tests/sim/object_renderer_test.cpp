#include "seegrasp/sim/object_renderer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/sim/sphere_renderer.hpp"
#include "seegrasp/vision/circle.hpp"

namespace seegrasp::sim {
namespace {

// Independent ray tests in the object frame (ray origin o, direction d): true if the ray's
// forward half hits the solid.
bool ray_hits(const ObjectShape& shape, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const Eigen::Vector3d& h = shape.half_extents;
  switch (shape.kind) {
    case ObjectShape::Kind::Sphere:
    case ObjectShape::Kind::Apple: {
      // Scale to the unit sphere.
      const Eigen::Vector3d os = o.cwiseQuotient(h), ds = d.cwiseQuotient(h);
      const double a = ds.squaredNorm(), b = os.dot(ds), c = os.squaredNorm() - 1.0;
      const double disc = b * b - a * c;
      return disc >= 0 && (-b + std::sqrt(disc)) > 0;
    }
    case ObjectShape::Kind::Box:
    case ObjectShape::Kind::Cylinder:
    case ObjectShape::Kind::LyingCylinder: {
      // Slabs in z (and x, y for the box); for the cylinder the radial quadratic.
      double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
      const int slabs = shape.kind == ObjectShape::Kind::Box ? 3 : 1;
      for (int k = 2; k >= 3 - slabs; --k) {
        if (std::abs(d[k]) < 1e-15) {
          if (std::abs(o[k]) > h[k]) return false;
          continue;
        }
        double a = (-h[k] - o[k]) / d[k], b = (h[k] - o[k]) / d[k];
        if (a > b) std::swap(a, b);
        t0 = std::max(t0, a);
        t1 = std::min(t1, b);
      }
      if (shape.cylindrical()) {
        const double a = d.x() * d.x() + d.y() * d.y();
        const double b = o.x() * d.x() + o.y() * d.y();
        const double c = o.x() * o.x() + o.y() * o.y() - h.x() * h.x();
        if (a < 1e-15) {
          if (c > 0) return false;
        } else {
          const double disc = b * b - a * c;
          if (disc < 0) return false;
          const double r = std::sqrt(disc);
          t0 = std::max(t0, (-b - r) / a);
          t1 = std::min(t1, (-b + r) / a);
        }
      }
      return t0 <= t1;
    }
  }
  return false;
}

// 16 x 16 supersampled exact coverage of every pixel.
cv::Mat supersampled(const PinholeCamera& cam, const ObjectShape& shape,
                     const Eigen::Isometry3d& camera_T_object) {
  const Eigen::Isometry3d object_T_camera = camera_T_object.inverse();
  const Eigen::Vector3d o = object_T_camera.translation();
  const int n = cam.resolution();
  cv::Mat out(n, n, CV_64FC1);
  for (int row = 0; row < n; ++row)
    for (int col = 0; col < n; ++col) {
      int inside = 0;
      for (int i = 0; i < 16; ++i)
        for (int j = 0; j < 16; ++j) {
          const Eigen::Vector3d r =
              cam.ray({col - 0.5 + (j + 0.5) / 16, row - 0.5 + (i + 0.5) / 16});
          inside += ray_hits(shape, o, object_T_camera.linear() * r);
        }
      out.at<double>(row, col) = inside / 256.0;
    }
  return out;
}

Eigen::Isometry3d random_pose(Rng& rng, double distance) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  const Eigen::Quaterniond q(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1),
                             rng.uniform(-1, 1));
  pose.linear() = q.normalized().toRotationMatrix();
  pose.translation() =
      Eigen::Vector3d(rng.uniform(-0.3, 0.3) * distance, rng.uniform(-0.3, 0.3) * distance, distance);
  return pose;
}

struct Case {
  const char* name;
  ObjectShape shape;
};

class ObjectMask : public ::testing::TestWithParam<Case> {};

TEST_P(ObjectMask, AgreesPixelByPixelWithSupersampledCoverage) {
  const PinholeCamera cam({.fov_deg = 70, .resolution = 96});
  const ObjectShape shape = GetParam().shape;
  Rng rng(5);
  cv::Mat mask;
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::Isometry3d pose = random_pose(rng, rng.uniform(0.12, 0.3));
    const ObjectSilhouette s = render_object_mask(cam, shape, pose, mask);
    ASSERT_TRUE(s.bounded);
    ASSERT_TRUE(s.fully_in_view);
    const cv::Mat exact = supersampled(cam, shape, pose);
    double worst = 0, sum_diff = 0, area = 0;
    for (int row = 0; row < 96; ++row)
      for (int col = 0; col < 96; ++col) {
        const double diff = mask.at<std::uint8_t>(row, col) / 255.0 - exact.at<double>(row, col);
        worst = std::max(worst, std::abs(diff));
        sum_diff += diff;
        area += exact.at<double>(row, col);
      }
    // Edge pixels: a distance ramp against the true covered fraction (corners of a box worst).
    std::printf("%s: worst pixel %.3f, area %.1f px^2 off by %.3f, analytic %.3f\n",
                GetParam().name, worst, area, sum_diff, s.area_px - area);
    EXPECT_LE(worst, 0.25) << GetParam().name << " trial " << trial;
    // Total area within a pixel or two of the exact coverage, as for the sphere.
    EXPECT_LE(std::abs(sum_diff), 1.5) << GetParam().name << " trial " << trial;
    // The analytic area (what the grasp distance is solved on) agrees with the exact one.
    EXPECT_NEAR(s.area_px, area, 0.5 + 2e-3 * area) << GetParam().name << " trial " << trial;
    const auto circle = vision::circle_from_mask(mask, vision::MaskEncoding::Coverage);
    ASSERT_TRUE(circle);
    EXPECT_LE(std::hypot(circle->centre.x - s.centroid.x, circle->centre.y - s.centroid.y), 0.05)
        << GetParam().name;
    EXPECT_LE(std::abs(circle->radius - s.equal_area_radius), 0.05) << GetParam().name;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, ObjectMask,
    ::testing::Values(Case{"apple", ObjectShape::apple(0.035, 0.031, 0.028)},
                      Case{"cylinder", ObjectShape::cylinder(0.03, 0.09)},
                      Case{"box", ObjectShape::box({0.02, 0.025, 0.035})}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(ObjectMask, AnAppleWithEqualAxesIsTheSphere) {
  const PinholeCamera cam({.fov_deg = 70, .resolution = 224});
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(0.03, -0.02, 0.2);
  cv::Mat apple, sphere;
  const ObjectSilhouette a =
      render_object_mask(cam, ObjectShape::apple(0.03, 0.03, 0.03), pose, apple);
  const SphereProjection s = render_sphere_mask(cam, pose.translation(), 0.03, sphere);
  cv::Mat diff;
  cv::absdiff(apple, sphere, diff);
  double worst = 0;
  cv::minMaxLoc(diff, nullptr, &worst);
  EXPECT_LE(worst, 1.0);
  EXPECT_NEAR(a.area_px, s.area_px, 1e-6 * s.area_px);
  EXPECT_NEAR(a.centroid.x, s.centre.x, 1e-9);
  EXPECT_NEAR(a.centroid.y, s.centre.y, 1e-9);
}

TEST(ObjectMask, ACylinderSeenAlongItsAxisIsItsNearCap) {
  const PinholeCamera cam({.fov_deg = 70, .resolution = 224});
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(0, 0, 0.2);  // axis along the optical axis
  cv::Mat mask;
  const ObjectSilhouette s = render_object_mask(cam, ObjectShape::cylinder(0.03, 0.08), pose, mask);
  // The near cap at 0.16 m: a disc of radius f r / z.
  const double expected = cam.focal_px() * 0.03 / 0.16;
  EXPECT_NEAR(s.equal_area_radius, expected, 0.01);
  EXPECT_NEAR(s.centroid.x, cam.principal_point().x, 1e-6);
}

TEST(ObjectMask, HiddenAndEnclosingCases) {
  const PinholeCamera cam({.fov_deg = 70, .resolution = 64});
  cv::Mat mask;
  for (const ObjectShape& shape : {ObjectShape::apple(0.03, 0.028, 0.025),
                                   ObjectShape::cylinder(0.03, 0.06),
                                   ObjectShape::box({0.02, 0.02, 0.03})}) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translation() = Eigen::Vector3d(0, 0, -0.5);  // behind
    ObjectSilhouette s = render_object_mask(cam, shape, pose, mask);
    EXPECT_FALSE(s.in_view);
    EXPECT_EQ(cv::countNonZero(mask), 0);
    pose.translation() = Eigen::Vector3d(0.005, 0, 0.002);  // camera inside
    s = render_object_mask(cam, shape, pose, mask);
    EXPECT_TRUE(s.camera_inside);
    EXPECT_EQ(cv::countNonZero(mask), 64 * 64);
    pose.translation() = Eigen::Vector3d(0, 0, 0.03 + 0.03);  // close but in front
    s = render_object_mask(cam, shape, pose, mask);
    EXPECT_TRUE(s.bounded);
    EXPECT_GT(cv::countNonZero(mask), 0);
  }
  // A box cut by the camera plane (not enclosing it) still covers part of the image.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(0.03, 0, 0.0);
  const ObjectSilhouette s = render_object_mask(cam, ObjectShape::box({0.02, 0.02, 0.02}), pose, mask);
  EXPECT_FALSE(s.bounded);
  EXPECT_GT(cv::countNonZero(mask), 0);
}

TEST(ObjectGraspDistance, MakesTheTargetDiscForEveryShape) {
  const vision::TargetImageConfig target;
  for (double fov : {70.0, 135.0}) {
    const PinholeCamera cam({.fov_deg = fov, .resolution = 224});
    for (const ObjectShape& shape :
         {ObjectShape::sphere(0.03), ObjectShape::apple(0.033, 0.03, 0.027),
          ObjectShape::cylinder(0.03, 0.09), ObjectShape::box({0.02, 0.025, 0.03})}) {
      const Eigen::Matrix3d r = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const double d = object_grasp_distance(shape, r, fov, target);
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.linear() = r;
      pose.translation() = Eigen::Vector3d(0, 0, d);
      cv::Mat mask;
      render_object_mask(cam, shape, pose, mask);
      const auto circle = vision::circle_from_mask(mask, vision::MaskEncoding::Coverage);
      ASSERT_TRUE(circle);
      EXPECT_NEAR(circle->radius, target.radius_fraction * 224, 0.05)
          << shape_name(shape.kind) << " fov " << fov;
    }
  }
  EXPECT_DOUBLE_EQ(object_grasp_distance(ObjectShape::sphere(0.03), Eigen::Matrix3d::Identity(), 70),
                   grasp_distance(0.03, 70));
}

TEST(TargetAtDistance, IsTheInverseOfTheGraspDistance) {
  for (double fov : {70.0, 135.0}) {
    for (const ObjectShape& shape :
         {ObjectShape::sphere(0.03), ObjectShape::apple(0.033, 0.03, 0.027),
          ObjectShape::cylinder(0.03, 0.09), ObjectShape::box({0.02, 0.025, 0.03})}) {
      const Eigen::Matrix3d r = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      for (double k : {1.8, 2.5, 3.5}) {
        const double distance = k * shape.bounding_radius();
        const vision::TargetImageConfig t = target_at_distance(shape, r, fov, distance);
        EXPECT_NEAR(object_grasp_distance(shape, r, fov, t), distance, 1e-6)
            << shape_name(shape.kind) << " fov " << fov << " at " << distance;
      }
    }
  }
  // Nearer than the object's surface, or a disc larger than the image: refused.
  EXPECT_THROW(target_at_distance(ObjectShape::sphere(0.03), Eigen::Matrix3d::Identity(), 70, 0.02),
               ConfigError);
  EXPECT_THROW(target_at_distance(ObjectShape::sphere(0.03), Eigen::Matrix3d::Identity(), 20, 0.031),
               ConfigError);
}

TEST(ObjectShape, RejectsBadSizesNamingTheField) {
  EXPECT_THROW(ObjectShape::sphere(-0.01).validate(), ConfigError);
  EXPECT_THROW(ObjectShape::box({0.02, std::nan(""), 0.02}).validate(), ConfigError);
  ObjectShape s = ObjectShape::sphere(0.03);
  s.half_extents.y() = 0.02;
  try {
    s.validate();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("half_extents"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_shape("banana", "--object"), ConfigError);
  EXPECT_EQ(parse_shape("cylinder", "--object"), ObjectShape::Kind::Cylinder);
}

TEST(ObjectShape, SupportAndInertiaOfKnownBodies) {
  const ObjectShape box = ObjectShape::box({0.01, 0.02, 0.03});
  EXPECT_NEAR(box.support({1, 1, 0}), (0.01 + 0.02) / std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(box.inertia_per_kg().z(), (0.02 * 0.02 + 0.04 * 0.04) / 12.0, 1e-15);
  const ObjectShape can = ObjectShape::cylinder(0.03, 0.1);
  EXPECT_NEAR(can.support({0, 0, -1}), 0.05, 1e-15);
  EXPECT_NEAR(can.inertia_per_kg().x(), (3 * 0.03 * 0.03 + 0.1 * 0.1) / 12.0, 1e-15);
  EXPECT_NEAR(ObjectShape::sphere(0.03).inertia_per_kg().x(), 0.4 * 0.03 * 0.03, 1e-15);
  EXPECT_NEAR(ObjectShape::apple(0.03, 0.02, 0.01).support({0, 1, 0}), 0.02, 1e-15);
}

}  // namespace
}  // namespace seegrasp::sim
