#include "seegrasp/sim/color_camera.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>
#include <string>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::sim {

// ---- validation ----

void Material::validate(const char* where) const {
  for (int k = 0; k < 3; ++k) {
    if (!(std::isfinite(albedo[k]) && albedo[k] >= 0 && albedo[k] <= 1)) {
      check::fail(where, "albedo", albedo[k], "linear RGB values in [0, 1]");
    }
  }
  check::in_range(where, "specular", specular, 0.0, 1.0);
  check::in_range(where, "shininess", shininess, 1.0, 10000.0);
  if (!(std::isfinite(mottle) && mottle >= 0 && mottle < 1)) {
    check::fail(where, "mottle", mottle, "a fraction in [0, 1)");
  }
  check::positive(where, "mottle_scale", mottle_scale);
}

void VisibleBody::validate(const char* where) const {
  if (!(half_extents.allFinite() && (half_extents.array() > 0).all())) {
    std::ostringstream v;
    v << "(" << half_extents.transpose() << ")";
    check::fail(where, "half_extents", v.str(), "three finite sizes > 0 (m)");
  }
  if (!base_T_body.matrix().allFinite()) {
    check::fail(where, "base_T_body", "non-finite", "a finite pose");
  }
  material.validate((std::string(where) + ".material").c_str());
}

namespace {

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

}  // namespace

double VisibleBody::bounding_radius() const { return bounding_radius_of(shape, half_extents); }

void TableLook::validate() const {
  material.validate("TableLook.material");
  check::positive("TableLook", "pattern_scale", pattern_scale);
  if (!(std::isfinite(pattern_contrast) && pattern_contrast >= 0 && pattern_contrast < 1)) {
    check::fail("TableLook", "pattern_contrast", pattern_contrast, "a fraction in [0, 1)");
  }
}

void Lighting::validate() const {
  if (!(base_to_light.allFinite() && base_to_light.norm() > 1e-9)) {
    check::fail("Lighting", "base_to_light", "zero or non-finite", "a direction toward the light");
  }
  check::non_negative("Lighting", "intensity", intensity);
  check::non_negative("Lighting", "ambient", ambient);
}

void SensorConfig::validate() const {
  constexpr const char* where = "SensorConfig";
  if (supersampling < 1 || supersampling > 4) {
    check::fail(where, "supersampling", supersampling, "an integer in [1, 4]");
  }
  check::in_range(where, "exposure_ev", exposure_ev, -6.0, 6.0);
  check::in_range(where, "shot_noise", shot_noise, 0.0, 0.1);
  check::in_range(where, "read_noise", read_noise, 0.0, 0.2);
  check::in_range(where, "blur_px", blur_px, 0.0, 10.0);
  check::in_range(where, "motion_blur_px", motion_blur_px, 0.0, 30.0);
  check::finite(where, "motion_blur_angle_deg", motion_blur_angle_deg);
}

void ColorScene::validate() const {
  if (has_table) {
    table.validate();
    table_look.validate();
  }
  for (int k = 0; k < 3; ++k) {
    if (!(std::isfinite(background[k]) && background[k] >= 0 && background[k] <= 1)) {
      check::fail("ColorScene", "background", background[k], "linear RGB values in [0, 1]");
    }
  }
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    bodies[i].validate(("ColorScene.bodies[" + std::to_string(i) + "]").c_str());
  }
  light.validate();
  sensor.validate();
}

double srgb_encode(double l) {
  l = std::clamp(l, 0.0, 1.0);
  return l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055;
}

double srgb_decode(double e) {
  e = std::clamp(e, 0.0, 1.0);
  return e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4);
}

namespace {

using Vec3 = Eigen::Vector3d;

// ---- procedural noise (hashes, not a random stream: a texture is a function of place) ----

std::uint64_t hash3(std::int64_t x, std::int64_t y, std::int64_t z, std::uint64_t seed) {
  // One multiply-xorshift mix of the three coordinates (a texture needs decorrelated lattice
  // values, not a random stream).
  std::uint64_t h = seed ^ (static_cast<std::uint64_t>(x) * 0x9e3779b97f4a7c15ULL) ^
                    (static_cast<std::uint64_t>(y) * 0xc2b2ae3d27d4eb4fULL) ^
                    (static_cast<std::uint64_t>(z) * 0x165667b19e3779f9ULL);
  h ^= h >> 31;
  h *= 0xbf58476d1ce4e5b9ULL;
  h ^= h >> 29;
  h *= 0x94d049bb133111ebULL;
  h ^= h >> 32;
  return h;
}

double lattice(std::int64_t x, std::int64_t y, std::int64_t z, std::uint64_t seed) {
  return static_cast<double>(hash3(x, y, z, seed) >> 11) * 0x1.0p-53;  // [0, 1)
}

double smooth(double t) { return t * t * (3.0 - 2.0 * t); }

// Value noise in [0, 1); `period` > 0 wraps the lattice in x and y (tileable textures).
double value_noise(double x, double y, double z, std::uint64_t seed, std::int64_t period = 0) {
  const double fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  const auto iz = static_cast<std::int64_t>(fz);
  const double tx = smooth(x - fx), ty = smooth(y - fy), tz = smooth(z - fz);
  const auto wrap = [&](std::int64_t v) {
    return period > 0 ? ((v % period) + period) % period : v;
  };
  double c[2][2][2];
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int d = 0; d < 2; ++d) c[a][b][d] = lattice(wrap(ix + a), wrap(iy + b), iz + d, seed);
  const auto lerp = [](double p, double q, double t) { return p + (q - p) * t; };
  const double x00 = lerp(c[0][0][0], c[1][0][0], tx), x10 = lerp(c[0][1][0], c[1][1][0], tx);
  const double x01 = lerp(c[0][0][1], c[1][0][1], tx), x11 = lerp(c[0][1][1], c[1][1][1], tx);
  return lerp(lerp(x00, x10, ty), lerp(x01, x11, ty), tz);
}

// Three octaves, in [-1, 1].
double fbm(double x, double y, std::uint64_t seed, std::int64_t period) {
  double sum = 0, norm = 0, amp = 1;
  for (int o = 0; o < 3; ++o) {
    sum += amp * (2.0 * value_noise(x, y, 0.0, seed + o, period) - 1.0);
    norm += amp;
    x *= 2, y *= 2, period *= 2, amp *= 0.5;
  }
  return sum / norm;
}

// The table's pattern as a tileable texture of relative albedo changes in [-1, 1]: kTexels
// texels per side, kUnits pattern cells per side.
constexpr int kTexels = 256;
constexpr int kUnits = 16;

cv::Mat make_pattern(TableLook::Pattern pattern, std::uint64_t seed) {
  cv::Mat tex(kTexels, kTexels, CV_32F, cv::Scalar(0));
  if (pattern == TableLook::Pattern::Plain) return tex;
  for (int j = 0; j < kTexels; ++j) {
    float* row = tex.ptr<float>(j);
    for (int i = 0; i < kTexels; ++i) {
      const double x = static_cast<double>(i) * kUnits / kTexels;
      const double y = static_cast<double>(j) * kUnits / kTexels;
      double v = 0;
      switch (pattern) {
        case TableLook::Pattern::Plain:
          break;
        case TableLook::Pattern::Noise:
          v = fbm(x, y, seed, kUnits);
          break;
        case TableLook::Pattern::Grain: {
          // Stripes along y, their phase bent by slow noise, plus fine fibres.
          const double bend = 1.2 * fbm(0.25 * x, 0.125 * y, seed, kUnits / 4);
          v = 0.75 * std::sin(2.0 * std::numbers::pi * (x + bend)) +
              0.25 * fbm(2.0 * x, 0.25 * y, seed + 7, kUnits * 2 / 4);
          break;
        }
        case TableLook::Pattern::Checker: {
          const int parity =
              (static_cast<int>(std::floor(x)) + static_cast<int>(std::floor(y))) & 1;
          v = (parity ? 0.85 : -0.85) + 0.15 * fbm(x, y, seed, kUnits);
          break;
        }
      }
      row[i] = static_cast<float>(std::clamp(v, -1.0, 1.0));
    }
  }
  return tex;
}

double sample_pattern(const cv::Mat& tex, double u, double v) {
  // u, v in texels; bilinear with wrap-around.
  const double fu = std::floor(u), fv = std::floor(v);
  const int i0 = static_cast<int>(static_cast<std::int64_t>(fu) & (kTexels - 1));
  const int j0 = static_cast<int>(static_cast<std::int64_t>(fv) & (kTexels - 1));
  const int i1 = (i0 + 1) & (kTexels - 1), j1 = (j0 + 1) & (kTexels - 1);
  const double a = u - fu, b = v - fv;
  const float* r0 = tex.ptr<float>(j0);
  const float* r1 = tex.ptr<float>(j1);
  return (1 - b) * ((1 - a) * r0[i0] + a * r0[i1]) + b * ((1 - a) * r1[i0] + a * r1[i1]);
}

// ---- bodies in the camera frame ----

struct Body {
  VisibleBody::Shape shape;
  Eigen::Matrix3d camera_R_body;
  Vec3 camera_p_body;
  Vec3 half, inv_half;
  double bound = 0;
  int col0 = 0, col1 = -1, row0 = 0, row1 = -1;  // pixels whose rays can hit it
  const Material* material = nullptr;
  std::uint64_t seed = 0;
};

struct Hit {
  double t = 0;
  Vec3 normal = Vec3::Zero();  // camera frame, unit, facing the ray
  Vec3 local = Vec3::Zero();   // body frame point (for mottling)
};

constexpr double kEps = 1e-9;

// Nearest hit with t in (kEps, t_max) of the ray o + t d (camera frame); false if none.
bool intersect(const Body& b, const Vec3& o, const Vec3& d, double t_max, Hit* hit) {
  const Vec3 ob = b.camera_R_body.transpose() * (o - b.camera_p_body);
  const Vec3 db = b.camera_R_body.transpose() * d;
  double t = 0;
  Vec3 nb = Vec3::Zero();
  switch (b.shape) {
    case VisibleBody::Shape::Sphere:
    case VisibleBody::Shape::Ellipsoid: {
      const Vec3 os = ob.cwiseProduct(b.inv_half), ds = db.cwiseProduct(b.inv_half);
      const double a = ds.squaredNorm(), h = os.dot(ds), c = os.squaredNorm() - 1.0;
      const double disc = h * h - a * c;
      if (disc < 0) return false;
      const double s = std::sqrt(disc);
      t = (-h - s) / a;
      if (t <= kEps) t = (-h + s) / a;
      if (t <= kEps || t >= t_max) return false;
      if (hit == nullptr) return true;
      const Vec3 p = ob + t * db;
      nb = p.cwiseProduct(b.inv_half).cwiseProduct(b.inv_half);
      break;
    }
    case VisibleBody::Shape::Box: {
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
      if (hit == nullptr) return true;
      nb = Vec3::Zero();
      nb[axis] = sign;
      break;
    }
    case VisibleBody::Shape::Cylinder: {
      const double r = b.half.x(), hz = b.half.z();
      double best = t_max;
      bool found = false;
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
              nb = Vec3(ob.x() + tc * db.x(), ob.y() + tc * db.y(), 0.0);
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
            nb = Vec3(0, 0, cap > 0 ? 1.0 : -1.0);
          }
        }
      }
      if (!found) return false;
      t = best;
      if (hit == nullptr) return true;
      break;
    }
  }
  hit->t = t;
  Vec3 n = (b.camera_R_body * nb).normalized();
  if (n.dot(d) > 0) n = -n;  // seen from inside: light the side facing the camera
  hit->normal = n;
  hit->local = ob + t * db;
  return true;
}

// Whether the ray from `o` toward the unit direction `l` hits any body (a shadow).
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

// Sensor noise needs many normal draws per frame, not exact tails: the sum of four 16-bit
// uniforms (one 64-bit draw), centred and scaled to unit variance (Irwin-Hall; bounded at
// +-3.46 sigma).
double approx_normal(Rng& rng) {
  const std::uint64_t r = rng.next_u64();
  const double sum =
      static_cast<double>((r & 0xffff) + ((r >> 16) & 0xffff) + ((r >> 32) & 0xffff) + (r >> 48)) /
      65536.0;
  return (sum - 2.0) * 1.7320508075688772;  // variance of the sum: 4/12
}

// The linear motion blur's point spread: a segment of `length` px at `angle`, rasterised by
// sampling it densely with bilinear weights, normalised to sum 1 (symmetric about its centre, so
// filter2D's correlation is the convolution).
cv::Mat motion_kernel(double length, double angle_deg) {
  const int half = static_cast<int>(std::ceil(length / 2.0)) + 1;
  cv::Mat k(2 * half + 1, 2 * half + 1, CV_32F, cv::Scalar(0));
  const double a = angle_deg * std::numbers::pi / 180.0;
  const int steps = std::max(2, static_cast<int>(std::ceil(length * 8)));
  for (int s = 0; s <= steps; ++s) {
    const double r = (static_cast<double>(s) / steps - 0.5) * length;
    const double x = half + r * std::cos(a), y = half + r * std::sin(a);
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const double fx = x - x0, fy = y - y0;
    k.at<float>(y0, x0) += static_cast<float>((1 - fx) * (1 - fy));
    k.at<float>(y0, x0 + 1) += static_cast<float>(fx * (1 - fy));
    k.at<float>(y0 + 1, x0) += static_cast<float>((1 - fx) * fy);
    k.at<float>(y0 + 1, x0 + 1) += static_cast<float>(fx * fy);
  }
  k /= cv::sum(k)[0];
  return k;
}

}  // namespace

struct ColorRenderer::Impl {
  cv::Mat linear;  // CV_32FC3, RGB, the image before the sensor
  cv::Mat blurred;
  cv::Mat ids;  // CV_32S: what each pixel centre's ray saw (edge detection for supersampling)
  std::vector<Body> bodies;
  // The table pattern, regenerated only when the scene's pattern or seed changes.
  cv::Mat pattern;
  TableLook::Pattern pattern_kind = TableLook::Pattern::Plain;
  std::uint64_t pattern_seed = 0;
  bool pattern_valid = false;
  std::array<std::uint8_t, 4097> to_srgb{};

  Impl() {
    for (int i = 0; i <= 4096; ++i) {
      to_srgb[i] = static_cast<std::uint8_t>(std::lround(255.0 * srgb_encode(i / 4096.0)));
    }
  }

  void render(const PinholeCamera& camera, const Eigen::Isometry3d& base_T_camera,
              const ColorScene& scene, Rng& rng, cv::Mat& bgr) {
    scene.validate();
    if (!base_T_camera.matrix().allFinite()) {
      throw ConfigError("ColorRenderer::render: base_T_camera is not finite");
    }
    const int n = camera.resolution();
    const Eigen::Isometry3d camera_T_base = base_T_camera.inverse();
    const Eigen::Matrix3d camera_R_base = camera_T_base.linear();

    bodies.clear();
    for (std::size_t i = 0; i < scene.bodies.size(); ++i) {
      const VisibleBody& v = scene.bodies[i];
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
      b.seed = scene.texture_seed + 0x1000 * (i + 1);
      screen_box(camera, b);
      bodies.push_back(b);
    }

    // The table in the camera frame: a point, the normal toward the camera's side, a tangent
    // basis in texels.
    const bool table = scene.has_table;
    Vec3 table_p, table_n, table_u, table_v;
    if (table) {
      const Vec3 n_base = scene.table.normal();
      Vec3 u_base = n_base.cross(Vec3::UnitY());
      if (u_base.norm() < 1e-6) u_base = n_base.cross(Vec3::UnitX());
      u_base.normalize();
      const Vec3 v_base = n_base.cross(u_base);
      table_p = camera_T_base * scene.table.pivot;
      table_n = camera_R_base * n_base;
      const double texels_per_m = kTexels / (kUnits * scene.table_look.pattern_scale);
      table_u = camera_R_base * u_base * texels_per_m;
      table_v = camera_R_base * v_base * texels_per_m;
      if (!pattern_valid || pattern_kind != scene.table_look.pattern ||
          pattern_seed != scene.texture_seed) {
        pattern = make_pattern(scene.table_look.pattern, scene.texture_seed);
        pattern_kind = scene.table_look.pattern;
        pattern_seed = scene.texture_seed;
        pattern_valid = true;
      }
    }

    const Vec3 light = (camera_R_base * scene.light.base_to_light).normalized();
    const double direct = scene.light.intensity, ambient = scene.light.ambient;
    const int ss = scene.sensor.supersampling;
    const double f = camera.focal_px();
    const cv::Point2d pp = camera.principal_point();
    const double weight = 1.0 / (ss * ss);
    const cv::Vec3d bg = scene.background;

    // Colour of the surface hit by the ray `d` (camera frame).
    // What a ray saw, for finding edges: -1 the room, 0 the table, 1 + i body i; times two, plus
    // one when the direct light reached it.
    int seen = 0;
    const auto shade = [&](const Vec3& d, int row, int col) -> cv::Vec3d {
      double best = 1e300;
      int which = -1;
      Hit hit, h;
      for (int i = 0; i < static_cast<int>(bodies.size()); ++i) {
        const Body& b = bodies[i];
        if (col < b.col0 || col > b.col1 || row < b.row0 || row > b.row1) continue;
        if (intersect(b, Vec3::Zero(), d, best, &h)) best = h.t, hit = h, which = i;
      }
      double t_table = -1;
      if (table) {
        const double den = table_n.dot(d);
        if (den < -1e-12) t_table = table_n.dot(table_p) / den;
      }
      const bool on_table = t_table > kEps && t_table < best;
      if (which < 0 && !on_table) {
        seen = -2;
        return bg;
      }
      Vec3 p, normal;
      cv::Vec3d albedo;
      const Material* m;
      if (on_table) {
        p = t_table * d;
        normal = table_n;
        m = &scene.table_look.material;
        const Vec3 q = p - table_p;
        const double mod = sample_pattern(pattern, q.dot(table_u), q.dot(table_v));
        albedo = m->albedo * (1.0 + scene.table_look.pattern_contrast * mod);
      } else {
        p = hit.t * d;
        normal = hit.normal;
        const Body& b = bodies[which];
        m = b.material;
        albedo = m->albedo;
        if (m->mottle > 0) {
          const Vec3 s = hit.local / m->mottle_scale;
          const double noise = 2.0 * value_noise(s.x(), s.y(), s.z(), b.seed) - 1.0;
          albedo *= 1.0 + m->mottle * noise;
        }
      }
      const double lambert = normal.dot(light);
      double lit = 0.0, highlight = 0.0;
      if (lambert > 0 && direct > 0 &&
          !(scene.light.shadows && occluded(bodies, p + 1e-6 * normal, light))) {
        lit = lambert;
        if (m->specular > 0) {
          const Vec3 half_vector = (light - d.normalized()).normalized();
          // Schlick's rational stand-in for x^n (no pow per sample): the same peak, a similar
          // falloff.
          const double x = std::max(0.0, normal.dot(half_vector));
          highlight = m->specular * x / (m->shininess - m->shininess * x + x);
        }
      }
      seen = 2 * (on_table ? 0 : 1 + which) + (lit > 0 ? 1 : 0);
      return albedo * (ambient + direct * lit) + cv::Vec3d::all(direct * highlight);
    };

    // One ray through each pixel centre; then the pixels on an edge (a neighbour saw another
    // surface, or light where this one saw shadow) again with ss x ss rays. Inside a surface the
    // shading varies slowly, so one sample is its mean to well within the sensor noise.
    linear.create(n, n, CV_32FC3);
    ids.create(n, n, CV_32S);
    const auto ray = [&](double u, double v) { return Vec3((u - pp.x) / f, (v - pp.y) / f, 1.0); };
    for (int row = 0; row < n; ++row) {
      cv::Vec3f* out = linear.ptr<cv::Vec3f>(row);
      int* id = ids.ptr<int>(row);
      for (int col = 0; col < n; ++col) {
        out[col] = cv::Vec3f(shade(ray(col, row), row, col));
        id[col] = seen;
      }
    }
    if (ss > 1) {
      for (int row = 0; row < n; ++row) {
        const int* up = ids.ptr<int>(std::max(0, row - 1));
        const int* id = ids.ptr<int>(row);
        const int* down = ids.ptr<int>(std::min(n - 1, row + 1));
        cv::Vec3f* out = linear.ptr<cv::Vec3f>(row);
        for (int col = 0; col < n; ++col) {
          const int c = id[col];
          const bool edge = up[col] != c || down[col] != c || id[std::max(0, col - 1)] != c ||
                            id[std::min(n - 1, col + 1)] != c;
          if (!edge) continue;
          cv::Vec3d sum(0, 0, 0);
          for (int sy = 0; sy < ss; ++sy) {
            for (int sx = 0; sx < ss; ++sx) {
              sum += shade(ray(col + (sx + 0.5) / ss - 0.5, row + (sy + 0.5) / ss - 0.5), row, col);
            }
          }
          out[col] = cv::Vec3f(sum * weight);
        }
      }
    }

    const SensorConfig& s = scene.sensor;
    if (s.blur_px > 0.05) {
      cv::GaussianBlur(linear, blurred, cv::Size(0, 0), s.blur_px, s.blur_px, cv::BORDER_REPLICATE);
      std::swap(linear, blurred);
    }
    if (s.motion_blur_px > 0.5) {
      cv::filter2D(linear, blurred, -1, motion_kernel(s.motion_blur_px, s.motion_blur_angle_deg),
                   cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
      std::swap(linear, blurred);
    }
    const double gain = std::exp2(s.exposure_ev);
    const bool noisy = s.shot_noise > 0 || s.read_noise > 0;
    const double read2 = s.read_noise * s.read_noise;
    bgr.create(n, n, CV_8UC3);
    for (int row = 0; row < n; ++row) {
      const cv::Vec3f* in = linear.ptr<cv::Vec3f>(row);
      cv::Vec3b* out = bgr.ptr<cv::Vec3b>(row);
      for (int col = 0; col < n; ++col) {
        double rgb[3] = {in[col][0] * gain, in[col][1] * gain, in[col][2] * gain};
        if (noisy) {
          for (int k = 0; k < 3; ++k) {
            rgb[k] += std::sqrt(s.shot_noise * std::max(rgb[k], 0.0) + read2) * approx_normal(rng);
          }
        }
        for (int k = 0; k < 3; ++k) {
          const double q = std::clamp(rgb[k], 0.0, 1.0) * 4096.0;
          out[col][2 - k] = to_srgb[static_cast<std::size_t>(q + 0.5)];  // RGB -> BGR
        }
      }
    }
  }
};

ColorRenderer::ColorRenderer() : impl_(std::make_unique<Impl>()) {}
ColorRenderer::~ColorRenderer() = default;
ColorRenderer::ColorRenderer(ColorRenderer&&) noexcept = default;
ColorRenderer& ColorRenderer::operator=(ColorRenderer&&) noexcept = default;

void ColorRenderer::render(const PinholeCamera& camera, const Eigen::Isometry3d& base_T_camera,
                           const ColorScene& scene, Rng& rng, cv::Mat& bgr) {
  impl_->render(camera, base_T_camera, scene, rng, bgr);
}

}  // namespace seegrasp::sim
