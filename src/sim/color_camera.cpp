#include "seegrasp/sim/color_camera.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>
#include <string>

#include "procedural_texture.hpp"
#include "ray_bodies.hpp"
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

double VisibleBody::bounding_radius() const {
  return detail::bounding_radius_of(shape, half_extents);
}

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
using detail::Body;
using detail::Hit;
using detail::intersect;
using detail::kEps;
using detail::occluded;
using detail::place_body;
using detail::kTexels;
using detail::kUnits;
using detail::make_pattern;
using detail::sample_pattern;
using detail::value_noise;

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

// The table in the camera frame: a point, the normal toward the camera's side, a tangent basis
// in texels.
struct TablePlane {
  bool present = false;
  Vec3 p, n, u, v;
};

TablePlane place_table(const Eigen::Isometry3d& camera_T_base, const ColorScene& scene) {
  TablePlane t;
  t.present = scene.has_table;
  if (!t.present) return t;
  const Eigen::Matrix3d camera_R_base = camera_T_base.linear();
  const Vec3 n_base = scene.table.normal();
  Vec3 u_base = n_base.cross(Vec3::UnitY());
  if (u_base.norm() < 1e-6) u_base = n_base.cross(Vec3::UnitX());
  u_base.normalize();
  const Vec3 v_base = n_base.cross(u_base);
  t.p = camera_T_base * scene.table.pivot;
  t.n = camera_R_base * n_base;
  const double texels_per_m = kTexels / (kUnits * scene.table_look.pattern_scale);
  t.u = camera_R_base * u_base * texels_per_m;
  t.v = camera_R_base * v_base * texels_per_m;
  return t;
}

// Colour of the surface hit by a ray (camera frame), and what the ray saw.
class Shader {
 public:
  Shader(const std::vector<Body>& bodies, const TablePlane& table, const cv::Mat& pattern,
         const ColorScene& scene, const Eigen::Matrix3d& camera_R_base)
      : bodies_(bodies),
        table_(table),
        pattern_(pattern),
        scene_(scene),
        light_((camera_R_base * scene.light.base_to_light).normalized()),
        direct_(scene.light.intensity),
        ambient_(scene.light.ambient) {}

  // The ray `d` through pixel (row, col): only bodies whose screen box holds the pixel count.
  cv::Vec3d operator()(const Vec3& d, int row, int col) {
    double best = 1e300;
    Hit hit;
    const int which = nearest_body(d, row, col, best, hit);
    double t_table = -1;
    if (table_.present) {
      const double den = table_.n.dot(d);
      if (den < -1e-12) t_table = table_.n.dot(table_.p) / den;
    }
    const bool on_table = t_table > kEps && t_table < best;
    if (which < 0 && !on_table) {
      seen = -2;
      return scene_.background;
    }
    Surface s = on_table ? table_surface(t_table * d) : body_surface(hit.t * d, hit, which);
    const auto [lit, highlight] = light_at(s, d);
    seen = 2 * (on_table ? 0 : 1 + which) + (lit > 0 ? 1 : 0);
    return s.albedo * (ambient_ + direct_ * lit) + cv::Vec3d::all(direct_ * highlight);
  }

  // What the last ray saw, for finding edges: -1 the room, 0 the table, 1 + i body i; times two,
  // plus one when the direct light reached it.
  int seen = 0;

 private:
  struct Surface {
    Vec3 p, normal;
    cv::Vec3d albedo;
    const Material* m;
  };

  int nearest_body(const Vec3& d, int row, int col, double& best, Hit& hit) const {
    int which = -1;
    Hit h;
    for (int i = 0; i < static_cast<int>(bodies_.size()); ++i) {
      const Body& b = bodies_[i];
      if (col < b.col0 || col > b.col1 || row < b.row0 || row > b.row1) continue;
      if (intersect(b, Vec3::Zero(), d, best, &h)) best = h.t, hit = h, which = i;
    }
    return which;
  }

  Surface table_surface(const Vec3& p) const {
    const Material* m = &scene_.table_look.material;
    const Vec3 q = p - table_.p;
    const double mod = sample_pattern(pattern_, q.dot(table_.u), q.dot(table_.v));
    return {p, table_.n, m->albedo * (1.0 + scene_.table_look.pattern_contrast * mod), m};
  }

  Surface body_surface(const Vec3& p, const Hit& hit, int which) const {
    const Body& b = bodies_[which];
    const Material* m = b.material;
    cv::Vec3d albedo = m->albedo;
    if (m->mottle > 0) {
      const Vec3 s = hit.local / m->mottle_scale;
      const double noise = 2.0 * value_noise(s.x(), s.y(), s.z(), b.seed) - 1.0;
      albedo *= 1.0 + m->mottle * noise;
    }
    return {p, hit.normal, albedo, m};
  }

  // The direct light's Lambert factor and the specular highlight at a surface seen along `d`.
  std::pair<double, double> light_at(const Surface& s, const Vec3& d) const {
    const double lambert = s.normal.dot(light_);
    double lit = 0.0, highlight = 0.0;
    if (lambert > 0 && direct_ > 0 &&
        !(scene_.light.shadows && occluded(bodies_, s.p + 1e-6 * s.normal, light_))) {
      lit = lambert;
      if (s.m->specular > 0) {
        const Vec3 half_vector = (light_ - d.normalized()).normalized();
        // Schlick's rational stand-in for x^n (no pow per sample): the same peak, a similar
        // falloff.
        const double x = std::max(0.0, s.normal.dot(half_vector));
        highlight = s.m->specular * x / (s.m->shininess - s.m->shininess * x + x);
      }
    }
    return {lit, highlight};
  }

  const std::vector<Body>& bodies_;
  const TablePlane& table_;
  const cv::Mat& pattern_;
  const ColorScene& scene_;
  const Vec3 light_;
  const double direct_, ambient_;
};

// The ray through image point (u, v) in pixel-centre coordinates (camera frame, z = 1).
struct PixelRays {
  double f;
  cv::Point2d pp;
  Vec3 operator()(double u, double v) const { return Vec3((u - pp.x) / f, (v - pp.y) / f, 1.0); }
};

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
    const Eigen::Isometry3d camera_T_base = base_T_camera.inverse();
    bodies.clear();
    for (std::size_t i = 0; i < scene.bodies.size(); ++i) {
      bodies.push_back(place_body(camera, camera_T_base, scene.bodies[i],
                                  scene.texture_seed + 0x1000 * (i + 1)));
    }
    const TablePlane table = place_table(camera_T_base, scene);
    if (table.present) refresh_pattern(scene);
    Shader shade(bodies, table, pattern, scene, camera_T_base.linear());
    const PixelRays rays{camera.focal_px(), camera.principal_point()};
    trace_pixel_centres(camera.resolution(), rays, shade);
    if (scene.sensor.supersampling > 1) {
      resample_edges(camera.resolution(), scene.sensor.supersampling, rays, shade);
    }
    blur(scene.sensor);
    expose(scene.sensor, rng, bgr);
  }

  void refresh_pattern(const ColorScene& scene) {
    if (!pattern_valid || pattern_kind != scene.table_look.pattern ||
        pattern_seed != scene.texture_seed) {
      pattern = make_pattern(scene.table_look.pattern, scene.texture_seed);
      pattern_kind = scene.table_look.pattern;
      pattern_seed = scene.texture_seed;
      pattern_valid = true;
    }
  }

  // One ray through each pixel centre; resample_edges then casts ss x ss rays for the pixels on
  // an edge (a neighbour saw another surface, or light where this one saw shadow). Inside a
  // surface the shading varies slowly, so one sample is its mean to well within the sensor noise.
  void trace_pixel_centres(int n, const PixelRays& ray, Shader& shade) {
    linear.create(n, n, CV_32FC3);
    ids.create(n, n, CV_32S);
    for (int row = 0; row < n; ++row) {
      cv::Vec3f* out = linear.ptr<cv::Vec3f>(row);
      int* id = ids.ptr<int>(row);
      for (int col = 0; col < n; ++col) {
        out[col] = cv::Vec3f(shade(ray(col, row), row, col));
        id[col] = shade.seen;
      }
    }
  }

  void resample_edges(int n, int ss, const PixelRays& ray, Shader& shade) {
    const double weight = 1.0 / (ss * ss);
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

  // The lens's blur, then the motion blur, on the linear image.
  void blur(const SensorConfig& s) {
    if (s.blur_px > 0.05) {
      cv::GaussianBlur(linear, blurred, cv::Size(0, 0), s.blur_px, s.blur_px, cv::BORDER_REPLICATE);
      std::swap(linear, blurred);
    }
    if (s.motion_blur_px > 0.5) {
      cv::filter2D(linear, blurred, -1, motion_kernel(s.motion_blur_px, s.motion_blur_angle_deg),
                   cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
      std::swap(linear, blurred);
    }
  }

  // Exposure, shot and read noise, then 8-bit sRGB in BGR order.
  void expose(const SensorConfig& s, Rng& rng, cv::Mat& bgr) const {
    const int n = linear.rows;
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
