#include "seegrasp/sim/object_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <sstream>
#include <vector>

#include "conic_raster.hpp"
#include "polygon_raster.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/sim/sphere_renderer.hpp"

namespace seegrasp::sim {

namespace {

// Hull shapes are clipped this far in front of the camera centre (m) before projection.
constexpr double kNearPlane = 1e-3;
// Largest gap (px) between a sampled cap polygon's edge and the true arc.
constexpr double kArcTolerancePx = 0.005;

void check_pose(const Eigen::Isometry3d& pose, const char* where) {
  if (!pose.matrix().allFinite()) {
    std::ostringstream out;
    out << where << ": camera_T_object is not finite: expected a finite pose";
    throw ConfigError(out.str());
  }
}

bool camera_inside(const ObjectShape& shape, const Eigen::Isometry3d& camera_T_object) {
  const Eigen::Vector3d p = camera_T_object.inverse() * Eigen::Vector3d::Zero();  // object frame
  const Eigen::Vector3d& h = shape.half_extents;
  switch (shape.kind) {
    case ObjectShape::Kind::Sphere:
      return p.norm() <= h.x();
    case ObjectShape::Kind::Apple:
      return p.cwiseQuotient(h).squaredNorm() <= 1.0;
    case ObjectShape::Kind::Cylinder:
    case ObjectShape::Kind::LyingCylinder:
      return std::hypot(p.x(), p.y()) <= h.x() && std::abs(p.z()) <= h.z();
    case ObjectShape::Kind::Box:
      return (p.cwiseAbs() - h).maxCoeff() <= 0.0;
  }
  return false;
}

void finish(const PinholeCamera& camera, ObjectSilhouette& s) {
  const double lo = -0.5, hi = camera.resolution() - 0.5;
  const cv::Rect2d& b = s.bounds;
  s.equal_area_radius = std::sqrt(s.area_px / std::numbers::pi);
  s.in_view = b.x < hi && b.x + b.width > lo && b.y < hi && b.y + b.height > lo;
  s.fully_in_view = s.bounded && b.x - 0.5 >= lo && b.x + b.width + 0.5 <= hi &&
                    b.y - 0.5 >= lo && b.y + b.height + 0.5 <= hi;
}

struct Scratch {
  std::vector<Eigen::Vector3d> points;           // camera frame
  std::vector<std::pair<int, int>> edges;        // of `points`, for clipping
  std::vector<Eigen::Vector2d> projected, hull;  // px
};

// The corners (box) or cap samples (cylinder) in the camera frame, and the edges between them.
void hull_points(const PinholeCamera& camera, const ObjectShape& shape,
                 const Eigen::Isometry3d& pose, Scratch& s) {
  s.points.clear();
  s.edges.clear();
  const Eigen::Matrix3d r = pose.linear();
  const Eigen::Vector3d& h = shape.half_extents;
  if (shape.kind == ObjectShape::Kind::Box) {
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector3d corner((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(),
                                   (i & 4) ? h.z() : -h.z());
      s.points.push_back(pose * corner);
    }
    for (int i = 0; i < 8; ++i)
      for (int bit = 1; bit < 8; bit <<= 1)
        if (!(i & bit)) s.edges.emplace_back(i, i | bit);
    return;
  }
  // Cylinder: enough samples per cap that the chord's sagitta r (1 - cos(pi / n)) stays under the
  // tolerance at the cap's largest possible image radius.
  const double z_min = std::max(pose.translation().z() - shape.bounding_radius(), kNearPlane);
  const double radius_px = camera.focal_px() * h.x() / z_min;
  int n = 12;
  if (radius_px > kArcTolerancePx) {
    const double step = std::acos(std::max(-1.0, 1.0 - kArcTolerancePx / radius_px));
    n = std::clamp(static_cast<int>(std::ceil(std::numbers::pi / step)), 12, 2048);
  }
  const Eigen::Vector3d e1 = r.col(0), e2 = r.col(1), axis = r.col(2);
  for (int cap = 0; cap < 2; ++cap) {
    const Eigen::Vector3d centre = pose.translation() + (cap == 0 ? h.z() : -h.z()) * axis;
    for (int i = 0; i < n; ++i) {
      const double t = 2.0 * std::numbers::pi * i / n;
      s.points.push_back(centre + h.x() * (std::cos(t) * e1 + std::sin(t) * e2));
    }
  }
  for (int i = 0; i < n; ++i) {
    s.edges.emplace_back(i, (i + 1) % n);
    s.edges.emplace_back(n + i, n + (i + 1) % n);
    s.edges.emplace_back(i, n + i);
  }
}

ObjectSilhouette hull_silhouette(const PinholeCamera& camera, const ObjectShape& shape,
                                 const Eigen::Isometry3d& pose, Scratch& s) {
  ObjectSilhouette out;
  hull_points(camera, shape, pose, s);
  const double f = camera.focal_px();
  const cv::Point2d pp = camera.principal_point();
  s.projected.clear();
  bool clipped = false;
  for (const Eigen::Vector3d& p : s.points) {
    if (p.z() >= kNearPlane) {
      s.projected.emplace_back(pp.x + f * p.x() / p.z(), pp.y + f * p.y() / p.z());
    } else {
      clipped = true;
    }
  }
  if (clipped) {
    // The part of the convex body in front of the near plane is the hull of the points in front
    // and of the edges' crossings of the plane.
    for (const auto& [i, j] : s.edges) {
      const Eigen::Vector3d& a = s.points[i];
      const Eigen::Vector3d& b = s.points[j];
      if ((a.z() < kNearPlane) == (b.z() < kNearPlane)) continue;
      const double t = (kNearPlane - a.z()) / (b.z() - a.z());
      const Eigen::Vector3d x = a + t * (b - a);
      s.projected.emplace_back(pp.x + f * x.x() / x.z(), pp.y + f * x.y() / x.z());
    }
  }
  out.bounded = !clipped;
  detail::convex_hull(s.projected, s.hull);
  if (s.hull.size() < 3) return out;  // entirely behind, or degenerate
  const detail::PolygonStats st = detail::polygon_stats(s.hull);
  out.bounds = cv::Rect2d(st.min.x(), st.min.y(), st.max.x() - st.min.x(), st.max.y() - st.min.y());
  out.area_px = st.area;
  out.centroid = cv::Point2d(st.centroid.x(), st.centroid.y());
  finish(camera, out);
  return out;
}

// The ellipsoid's tangent cone, and whether the body lies wholly in front of or behind the camera.
struct ApplePlacement {
  detail::ImageConic conic;
  double z_min = 0.0, z_max = 0.0;  // m, the body's extent along the optical axis
};

ApplePlacement apple_placement(const PinholeCamera& camera, const ObjectShape& shape,
                               const Eigen::Isometry3d& pose) {
  const Eigen::Matrix3d r = pose.linear();
  const Eigen::Vector3d h2 = shape.half_extents.cwiseProduct(shape.half_extents);
  const Eigen::Matrix3d m = r * h2.cwiseInverse().asDiagonal() * r.transpose();
  const Eigen::Matrix3d m_inv = r * h2.asDiagonal() * r.transpose();
  ApplePlacement a;
  a.conic = detail::ellipsoid_conic(m, pose.translation(), camera.focal_px());
  const double reach = std::sqrt(m_inv(2, 2));  // support of the ellipsoid along camera z
  a.z_min = pose.translation().z() - reach;
  a.z_max = pose.translation().z() + reach;
  return a;
}

ObjectSilhouette apple_silhouette(const PinholeCamera& camera, const ApplePlacement& a) {
  ObjectSilhouette out;
  if (a.z_max <= 0) return out;  // behind the camera
  Eigen::Vector2d centre, half;
  double area = 0.0;
  if (a.z_min > 0 && a.conic.ellipse(centre, area, half)) {
    const cv::Point2d pp = camera.principal_point();
    out.bounded = true;
    out.area_px = area;
    out.centroid = cv::Point2d(pp.x + centre.x(), pp.y + centre.y());
    out.bounds = cv::Rect2d(out.centroid.x - half.x(), out.centroid.y - half.y(), 2 * half.x(),
                            2 * half.y());
    finish(camera, out);
    return out;
  }
  out.in_view = true;  // cut by the camera plane: conservatively in view
  return out;
}

ObjectSilhouette from_sphere(const PinholeCamera& camera, const SphereProjection& p) {
  ObjectSilhouette out;
  out.camera_inside = p.kind == SilhouetteKind::Inside;
  out.bounded = p.kind == SilhouetteKind::Ellipse;
  out.in_view = p.in_view;
  if (!out.bounded) return out;
  out.bounds = p.bounds;
  out.area_px = p.area_px;
  out.centroid = p.centre;
  finish(camera, out);
  return out;
}

void fill(cv::Mat& mask, int n, int value) {
  for (int row = 0; row < n; ++row) std::memset(mask.ptr(row), value, n);
}

}  // namespace

ObjectSilhouette project_object(const PinholeCamera& camera, const ObjectShape& shape,
                                const Eigen::Isometry3d& camera_T_object) {
  shape.validate();
  check_pose(camera_T_object, "project_object");
  if (shape.kind == ObjectShape::Kind::Sphere) {
    return from_sphere(camera,
                       project_sphere(camera, camera_T_object.translation(), shape.half_extents.x()));
  }
  if (camera_inside(shape, camera_T_object)) {
    ObjectSilhouette s;
    s.camera_inside = s.in_view = true;
    return s;
  }
  if (shape.kind == ObjectShape::Kind::Apple) {
    return apple_silhouette(camera, apple_placement(camera, shape, camera_T_object));
  }
  thread_local Scratch scratch;
  return hull_silhouette(camera, shape, camera_T_object, scratch);
}

ObjectSilhouette render_object_mask(const PinholeCamera& camera, const ObjectShape& shape,
                                    const Eigen::Isometry3d& camera_T_object, cv::Mat& mask) {
  shape.validate();
  check_pose(camera_T_object, "render_object_mask");
  const int n = camera.resolution();
  if (shape.kind == ObjectShape::Kind::Sphere) {
    return from_sphere(camera, render_sphere_mask(camera, camera_T_object.translation(),
                                                  shape.half_extents.x(), mask));
  }
  mask.create(n, n, CV_8UC1);
  if (camera_inside(shape, camera_T_object)) {
    fill(mask, n, 255);
    ObjectSilhouette s;
    s.camera_inside = s.in_view = true;
    return s;
  }
  fill(mask, n, 0);
  if (shape.kind == ObjectShape::Kind::Apple) {
    const ApplePlacement a = apple_placement(camera, shape, camera_T_object);
    const ObjectSilhouette s = apple_silhouette(camera, a);
    if (!s.in_view) return s;
    int row_lo = 0, row_hi = n - 1, col_lo = 0, col_hi = n - 1;
    if (s.bounded) {
      // The bounding box grown by one pixel covers every pixel with non-zero coverage.
      row_lo = std::max(0, static_cast<int>(std::floor(s.bounds.y - 1.0)));
      row_hi = std::min(n - 1, static_cast<int>(std::ceil(s.bounds.y + s.bounds.height + 1.0)));
      col_lo = std::max(0, static_cast<int>(std::floor(s.bounds.x - 1.0)));
      col_hi = std::min(n - 1, static_cast<int>(std::ceil(s.bounds.x + s.bounds.width + 1.0)));
    }
    const cv::Point2d pp = camera.principal_point();
    detail::rasterize_conic(a.conic, pp.x, pp.y, row_lo, row_hi, col_lo, col_hi, mask);
    return s;
  }
  thread_local Scratch scratch;
  const ObjectSilhouette s = hull_silhouette(camera, shape, camera_T_object, scratch);
  if (s.in_view) detail::rasterize_convex_polygon(scratch.hull, mask);
  return s;
}

double object_grasp_distance(const ObjectShape& shape, const Eigen::Matrix3d& camera_R_object,
                             double fov_deg, const vision::TargetImageConfig& target) {
  shape.validate();
  target.validate();
  if (shape.kind == ObjectShape::Kind::Sphere) {
    return grasp_distance(shape.half_extents.x(), fov_deg, target);
  }
  if (!camera_R_object.allFinite() ||
      !(camera_R_object.transpose() * camera_R_object).isApprox(Eigen::Matrix3d::Identity(), 1e-6)) {
    throw ConfigError("object_grasp_distance: camera_R_object is not a rotation matrix");
  }
  // The equal-area radius shrinks monotonically as the object moves away along the axis:
  // bisection on the distance. The resolution only sets the units (radii scale with it).
  const PinholeCamera camera({.fov_deg = fov_deg, .resolution = 512});
  const double wanted = target.radius_fraction * camera.resolution();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = camera_R_object;
  const auto radius_at = [&](double distance) {
    pose.translation() = Eigen::Vector3d(0, 0, distance);
    return project_object(camera, shape, pose).equal_area_radius;
  };
  double near = shape.bounding_radius() + 2.0 * kNearPlane;
  double far = 2.0 * near;
  while (radius_at(far) > wanted) far *= 2.0;
  if (radius_at(near) < wanted) return near;  // a FOV so narrow the target needs the camera inside
  for (int i = 0; i < 50 && far - near > 1e-9; ++i) {
    const double mid = 0.5 * (near + far);
    (radius_at(mid) > wanted ? near : far) = mid;
  }
  return 0.5 * (near + far);
}

vision::TargetImageConfig target_at_distance(const ObjectShape& shape,
                                             const Eigen::Matrix3d& camera_R_object, double fov_deg,
                                             double distance) {
  shape.validate();
  if (!(std::isfinite(distance) && distance > shape.bounding_radius() + kNearPlane)) {
    throw ConfigError("target_at_distance: distance = " + std::to_string(distance) +
                      " m: expected more than the object's bounding radius " +
                      std::to_string(shape.bounding_radius()) + " m (the camera outside it)");
  }
  if (!camera_R_object.allFinite() ||
      !(camera_R_object.transpose() * camera_R_object).isApprox(Eigen::Matrix3d::Identity(), 1e-6)) {
    throw ConfigError("target_at_distance: camera_R_object is not a rotation matrix");
  }
  // The resolution only sets the units (radii scale with it), as in object_grasp_distance.
  const PinholeCamera camera({.fov_deg = fov_deg, .resolution = 512});  // checks the FOV
  vision::TargetImageConfig target;
  if (shape.kind == ObjectShape::Kind::Sphere) {
    // The inverse of grasp_distance's D = R sqrt(1 + t^2) / t, t = 2 radius_fraction tan(FOV/2).
    const double k = distance / shape.half_extents.x();
    const double t = 1.0 / std::sqrt(k * k - 1.0);
    target.radius_fraction = t / (2.0 * std::tan(0.5 * fov_deg * std::numbers::pi / 180.0));
  } else {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = camera_R_object;
    pose.translation() = Eigen::Vector3d(0, 0, distance);
    target.radius_fraction = project_object(camera, shape, pose).equal_area_radius / 512.0;
  }
  target.validate();
  return target;
}

}  // namespace seegrasp::sim
