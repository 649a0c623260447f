#include "ray_bodies.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

namespace seegrasp::sim::detail {

double bounding_radius_of(VisibleBody::Shape shape, const Eigen::Vector3d& half_extents) {
  switch (shape) {
    case VisibleBody::Shape::Sphere:
    case VisibleBody::Shape::Ellipsoid:
      return half_extents.maxCoeff();
    case VisibleBody::Shape::Cylinder:
      return std::hypot(half_extents.x(), half_extents.z());
    case VisibleBody::Shape::Box:
      return half_extents.norm();
  }
  return half_extents.norm();
}

namespace {

// The intersections below take the ray in the body frame (ob + t db) and find its nearest hit
// with t in (kEps, t_max); the body-frame normal (not unit) is written only where asked for, so
// that a shadow ray pays for none.

bool hit_ellipsoid(const Body& b, const Vec3& ob, const Vec3& db, double t_max, double& t,
                   Vec3* nb) {
  const Vec3 os = ob.cwiseProduct(b.inv_half), ds = db.cwiseProduct(b.inv_half);
  const double a = ds.squaredNorm(), h = os.dot(ds), c = os.squaredNorm() - 1.0;
  const double disc = h * h - a * c;
  if (disc < 0) return false;
  const double s = std::sqrt(disc);
  t = (-h - s) / a;
  if (t <= kEps) t = (-h + s) / a;
  if (t <= kEps || t >= t_max) return false;
  if (nb != nullptr) {
    const Vec3 p = ob + t * db;
    *nb = p.cwiseProduct(b.inv_half).cwiseProduct(b.inv_half);
  }
  return true;
}

bool hit_box(const Body& b, const Vec3& ob, const Vec3& db, double t_max, double& t, Vec3* nb) {
  double t0 = -1e300, t1 = 1e300;
  int axis = 0;
  double sign = 1;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(db[i]) < 1e-15) {
      if (std::abs(ob[i]) > b.half[i]) return false;
      continue;
    }
    double ta = (-b.half[i] - ob[i]) / db[i], tb = (b.half[i] - ob[i]) / db[i];
    const double s = db[i] > 0 ? -1.0 : 1.0;  // the face entered first faces the ray
    if (ta > tb) std::swap(ta, tb);
    if (ta > t0) t0 = ta, axis = i, sign = s;
    t1 = std::min(t1, tb);
  }
  if (t0 > t1 || t1 <= kEps) return false;
  t = t0 > kEps ? t0 : t1;
  if (t >= t_max) return false;
  if (nb != nullptr) {
    *nb = Vec3::Zero();
    (*nb)[axis] = sign;
  }
  return true;
}

bool hit_cylinder(const Body& b, const Vec3& ob, const Vec3& db, double t_max, double& t,
                  Vec3* nb) {
  const double r = b.half.x(), hz = b.half.z();
  double best = t_max;
  bool found = false;
  Vec3 n = Vec3::Zero();
  const double a = db.x() * db.x() + db.y() * db.y();
  if (a > 1e-18) {
    const double h = ob.x() * db.x() + ob.y() * db.y();
    const double c = ob.x() * ob.x() + ob.y() * ob.y() - r * r;
    const double disc = h * h - a * c;
    if (disc >= 0) {
      const double s = std::sqrt(disc);
      for (double tc : {(-h - s) / a, (-h + s) / a}) {
        if (tc > kEps && tc < best && std::abs(ob.z() + tc * db.z()) <= hz) {
          best = tc, found = true;
          n = Vec3(ob.x() + tc * db.x(), ob.y() + tc * db.y(), 0.0);
          break;
        }
      }
    }
  }
  if (std::abs(db.z()) > 1e-15) {
    for (double cap : {-hz, hz}) {
      const double tc = (cap - ob.z()) / db.z();
      const double x = ob.x() + tc * db.x(), y = ob.y() + tc * db.y();
      if (tc > kEps && tc < best && x * x + y * y <= r * r) {
        best = tc, found = true;
        n = Vec3(0, 0, cap > 0 ? 1.0 : -1.0);
      }
    }
  }
  if (!found) return false;
  t = best;
  if (nb != nullptr) *nb = n;
  return true;
}

}  // namespace

bool intersect(const Body& b, const Vec3& o, const Vec3& d, double t_max, Hit* hit) {
  const Vec3 ob = b.camera_R_body.transpose() * (o - b.camera_p_body);
  const Vec3 db = b.camera_R_body.transpose() * d;
  double t = 0;
  Vec3 nb = Vec3::Zero();
  Vec3* wanted = hit != nullptr ? &nb : nullptr;
  bool found = false;
  switch (b.shape) {
    case VisibleBody::Shape::Sphere:
    case VisibleBody::Shape::Ellipsoid:
      found = hit_ellipsoid(b, ob, db, t_max, t, wanted);
      break;
    case VisibleBody::Shape::Box:
      found = hit_box(b, ob, db, t_max, t, wanted);
      break;
    case VisibleBody::Shape::Cylinder:
      found = hit_cylinder(b, ob, db, t_max, t, wanted);
      break;
  }
  if (!found || hit == nullptr) return found;
  hit->t = t;
  Vec3 n = (b.camera_R_body * nb).normalized();
  if (n.dot(d) > 0) n = -n;  // seen from inside: light the side facing the camera
  hit->normal = n;
  hit->local = ob + t * db;
  return true;
}

bool occluded(const std::vector<Body>& bodies, const Vec3& o, const Vec3& l) {
  for (const Body& b : bodies) {
    const Vec3 oc = b.camera_p_body - o;
    const double along = oc.dot(l);
    if (along < -b.bound) continue;
    if (oc.squaredNorm() - along * along > b.bound * b.bound) continue;
    if (intersect(b, o, l, 1e300, nullptr)) return true;
  }
  return false;
}

namespace {

// The pixels (inclusive) whose rays can reach a bounding sphere of radius `bound` at `c`
// (camera frame): the box of the projected corners of its bounding cube, or the whole image
// when the cube reaches the camera plane.
void screen_box(const PinholeCamera& camera, Body& b) {
  const int n = camera.resolution();
  b.col0 = 0, b.row0 = 0, b.col1 = n - 1, b.row1 = n - 1;
  const Vec3& c = b.camera_p_body;
  if (c.z() - b.bound <= 1e-3) {
    if (c.z() + b.bound <= 0) b.col1 = b.row1 = -1;  // entirely behind the camera
    return;
  }
  double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
  for (int k = 0; k < 8; ++k) {
    const Vec3 p = c + b.bound * Vec3(k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1);
    const std::optional<cv::Point2d> q = camera.project(p);
    if (!q) return;
    u0 = std::min(u0, q->x), u1 = std::max(u1, q->x);
    v0 = std::min(v0, q->y), v1 = std::max(v1, q->y);
  }
  const auto clamp_px = [n](double v) {
    return static_cast<int>(std::clamp(v, -1.0, static_cast<double>(n)));
  };
  b.col0 = std::max(0, clamp_px(std::floor(u0 - 1)));
  b.col1 = std::min(n - 1, clamp_px(std::ceil(u1 + 1)));
  b.row0 = std::max(0, clamp_px(std::floor(v0 - 1)));
  b.row1 = std::min(n - 1, clamp_px(std::ceil(v1 + 1)));
}

}  // namespace

Body place_body(const PinholeCamera& camera, const Eigen::Isometry3d& camera_T_base,
                const VisibleBody& v, std::uint64_t seed) {
  Body b;
  b.shape = v.shape;
  const Eigen::Isometry3d camera_T_body = camera_T_base * v.base_T_body;
  b.camera_R_body = camera_T_body.linear();
  b.camera_p_body = camera_T_body.translation();
  b.half = v.half_extents;
  if (v.shape == VisibleBody::Shape::Sphere) b.half.setConstant(v.half_extents.x());
  if (v.shape == VisibleBody::Shape::Cylinder) b.half.y() = b.half.x();
  b.inv_half = b.half.cwiseInverse();
  b.bound = bounding_radius_of(v.shape, b.half);
  b.material = &v.material;
  b.seed = seed;
  screen_box(camera, b);
  return b;
}

}  // namespace seegrasp::sim::detail
