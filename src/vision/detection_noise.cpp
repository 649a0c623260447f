#include "seegrasp/vision/detection_noise.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <sstream>
#include <type_traits>

#include "seegrasp/core/config_check.hpp"

namespace seegrasp::vision {

DetectionNoiseConfig DetectionNoiseConfig::training_default() {
  // The generator's noise since its first version, given as fractions of the image side and
  // restated here in pixels of the quick preset's 96 px camera.
  DetectionNoiseConfig c;
  c.jitter_probability = 0.5;
  c.centre_jitter_px = 0.3;
  c.size_jitter = 0.02;
  c.occlusion_probability = 0.1;
  c.occlusion_max_fraction = 0.3;
  c.box_probability = 0.2;
  c.box_edge_jitter_px = 0.4;
  return c;
}

DetectionNoiseConfig DetectionNoiseConfig::robust_training() {
  DetectionNoiseConfig c = training_default();
  c.jitter_probability = 1.0;
  c.centre_jitter_px = 2.0;
  c.size_jitter = 0.05;
  return c;
}

namespace {

bool jitter_enabled(const DetectionNoiseConfig& c) {
  return c.jitter_probability > 0 &&
         (c.centre_jitter_px > 0 || c.size_jitter > 0 || c.size_bias != 0);
}

// A standard normal cut at 3 sigma: a rare 5-sigma draw must not turn a jitter into a jump.
double bounded_normal(Rng& rng) { return std::clamp(rng.normal(), -3.0, 3.0); }

}  // namespace

bool DetectionNoiseConfig::any() const {
  return jitter_enabled(*this) || occlusion_probability > 0 || box_probability > 0 ||
         dropout_rate > 0 || false_detection_rate > 0 || latency_frames > 0;
}

void DetectionNoiseConfig::validate() const {
  constexpr const char* where = "DetectionNoiseConfig";
  check::in_range(where, "jitter_probability", jitter_probability, 0.0, 1.0);
  check::non_negative(where, "centre_jitter_px", centre_jitter_px);
  check::in_range(where, "size_bias", size_bias, -0.5, 0.5);
  check::in_range(where, "size_jitter", size_jitter, 0.0, 0.5);
  check::in_range(where, "occlusion_probability", occlusion_probability, 0.0, 1.0);
  if (!(std::isfinite(occlusion_max_fraction) && occlusion_max_fraction >= 0 &&
        occlusion_max_fraction < 1)) {
    check::fail(where, "occlusion_max_fraction", occlusion_max_fraction, "a fraction in [0, 1)");
  }
  check::in_range(where, "box_probability", box_probability, 0.0, 1.0);
  check::non_negative(where, "box_edge_jitter_px", box_edge_jitter_px);
  check::in_range(where, "dropout_rate", dropout_rate, 0.0, 1.0);
  check::in_range(where, "false_detection_rate", false_detection_rate, 0.0, 1.0);
  if (!(std::isfinite(false_radius_min) && false_radius_min > 0 && false_radius_min <= 1)) {
    check::fail(where, "false_radius_min", false_radius_min, "a fraction in (0, 1]");
  }
  if (!(std::isfinite(false_radius_max) && false_radius_max >= false_radius_min &&
        false_radius_max <= 1)) {
    check::fail(where, "false_radius_max", false_radius_max, "a fraction in [false_radius_min, 1]");
  }
  if (latency_frames < 0 || latency_frames > 100) {
    check::fail(where, "latency_frames", latency_frames, "an integer in [0, 100]");
  }
}

namespace {

// Each field once, for noise_fields and parse_detection_noise.
template <typename Visit>
void for_each_field(DetectionNoiseConfig& c, Visit&& visit) {
  visit("jitter_probability", c.jitter_probability);
  visit("centre_jitter_px", c.centre_jitter_px);
  visit("size_bias", c.size_bias);
  visit("size_jitter", c.size_jitter);
  visit("occlusion_probability", c.occlusion_probability);
  visit("occlusion_max_fraction", c.occlusion_max_fraction);
  visit("box_probability", c.box_probability);
  visit("box_edge_jitter_px", c.box_edge_jitter_px);
  visit("dropout_rate", c.dropout_rate);
  visit("false_detection_rate", c.false_detection_rate);
  visit("false_radius_min", c.false_radius_min);
  visit("false_radius_max", c.false_radius_max);
  visit("latency_frames", c.latency_frames);
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  while (!s.empty() && s.back() == ' ') s.remove_suffix(1);
  return s;
}

}  // namespace

std::vector<std::pair<std::string, double>> noise_fields(const DetectionNoiseConfig& config) {
  std::vector<std::pair<std::string, double>> out;
  DetectionNoiseConfig copy = config;
  for_each_field(copy, [&](const char* name, const auto& value) {
    out.emplace_back(name, static_cast<double>(value));
  });
  return out;
}

DetectionNoiseConfig parse_detection_noise(std::string_view text, std::string_view where) {
  DetectionNoiseConfig c;
  std::string names;
  for_each_field(c, [&](const char* name, const auto&) {
    names += names.empty() ? "" : ", ";
    names += name;
  });
  const auto fail = [&](std::string_view item, std::string_view why) {
    std::ostringstream out;
    out << where << " = \"" << text << "\": item \"" << item << "\" " << why
        << " (expected \"none\", \"training\", \"robust\" or NAME=VALUE with NAME one of " << names << ")";
    throw ConfigError(out.str());
  };
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t comma = std::min(text.find(',', begin), text.size());
    const std::string_view item = trim(text.substr(begin, comma - begin));
    begin = comma + 1;
    if (item.empty()) {
      if (comma == text.size() && text.empty()) break;
      fail(item, "is empty");
    }
    if (item == "none") {
      c = DetectionNoiseConfig::none();
      continue;
    }
    if (item == "training") {
      c = DetectionNoiseConfig::training_default();
      continue;
    }
    if (item == "robust") {
      c = DetectionNoiseConfig::robust_training();
      continue;
    }
    const std::size_t eq = item.find('=');
    if (eq == std::string_view::npos) fail(item, "is not NAME=VALUE");
    const std::string_view name = trim(item.substr(0, eq)), value = trim(item.substr(eq + 1));
    bool known = false;
    for_each_field(c, [&](const char* field, auto& target) {
      if (name != field) return;
      known = true;
      using T = std::remove_reference_t<decltype(target)>;
      T parsed{};
      const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), parsed);
      if (ec != std::errc() || end != value.data() + value.size() || value.empty()) {
        fail(item,
             std::is_integral_v<T> ? "does not have an integer value" : "does not have a number");
      }
      target = parsed;
    });
    if (!known) fail(item, "names no field");
  }
  try {
    c.validate();
  } catch (const ConfigError& e) {
    throw ConfigError(std::string(where) + " = \"" + std::string(text) + "\": " + e.what());
  }
  return c;
}

DetectionNoiseConfig scaled(const DetectionNoiseConfig& config, double scale) {
  check::non_negative("scaled", "scale", scale);
  DetectionNoiseConfig c = config;
  c.centre_jitter_px *= scale;
  c.size_bias = std::clamp(c.size_bias * scale, -0.5, 0.5);
  c.size_jitter = std::min(0.5, c.size_jitter * scale);
  c.box_edge_jitter_px *= scale;
  c.occlusion_probability = std::min(1.0, c.occlusion_probability * scale);
  c.dropout_rate = std::min(1.0, c.dropout_rate * scale);
  c.false_detection_rate = std::min(1.0, c.false_detection_rate * scale);
  return c;
}

std::optional<Circle> occlude_circle(const Circle& circle, double fraction, bool top,
                                     cv::Rect2d* visible_box) {
  const double r = circle.radius;
  const double f = std::clamp(fraction, 0.0, 1.0);
  if (!(r > 0) || f >= 1.0) return std::nullopt;
  // The cut chord lies at signed distance d from the centre (d < 0: past it); the removed
  // circular segment has area r^2 acos(d / r) - d sqrt(r^2 - d^2) and its centroid lies
  // 2 (r^2 - d^2)^(3/2) / (3 area) from the centre.
  const double d = r - 2.0 * r * f;
  const double half_chord = std::sqrt(std::max(0.0, r * r - d * d));
  const double removed = r * r * std::acos(std::clamp(d / r, -1.0, 1.0)) - d * half_chord;
  const double full = std::numbers::pi * r * r;
  const double left = full - removed;
  if (!(left > 0)) return std::nullopt;
  const double removed_arm =
      removed > 0 ? 2.0 * half_chord * half_chord * half_chord / (3.0 * removed) : 0.0;
  // The visible part's centroid moves away from the cut.
  const double shift = removed * removed_arm / left;
  const double sign = top ? 1.0 : -1.0;
  // An ellipse's cut is taken as its equal-area disc's; its direction is kept (approximate: the
  // cut shortens the silhouette along the image's y too).
  Circle out{{circle.centre.x, circle.centre.y + sign * shift},
             std::sqrt(left / std::numbers::pi),
             circle.elongation,
             circle.angle};
  if (visible_box != nullptr) {
    const double half_width = d >= 0 ? r : half_chord;
    const double y0 = top ? circle.centre.y - d : circle.centre.y - r;
    const double y1 = top ? circle.centre.y + r : circle.centre.y + d;
    *visible_box = cv::Rect2d(circle.centre.x - half_width, y0, 2.0 * half_width, y1 - y0);
  }
  return out;
}

DetectionNoise::DetectionNoise(const DetectionNoiseConfig& config) : config_(config) {
  config_.validate();
  line_.resize(static_cast<std::size_t>(config_.latency_frames));
}

void DetectionNoise::reset() {
  head_ = 0;
  filled_ = 0;
  for (auto& slot : line_) slot.reset();
}

std::optional<Circle> DetectionNoise::apply(const std::optional<Circle>& detection, cv::Size image,
                                            Rng& rng, AppliedNoise* applied) {
  const DetectionNoiseConfig& c = config_;
  AppliedNoise a;
  std::optional<Circle> out = detection;
  if (out && !(std::isfinite(out->centre.x) && std::isfinite(out->centre.y) &&
               std::isfinite(out->radius) && out->radius >= 0)) {
    out.reset();  // nothing sensible to perturb; the Observation reports it as no detection
  }

  if (jitter_enabled(c) && rng.uniform() < c.jitter_probability) {
    const double sx = bounded_normal(rng) * c.centre_jitter_px;
    const double sy = bounded_normal(rng) * c.centre_jitter_px;
    const double scale = std::max(0.5, 1.0 + c.size_bias + bounded_normal(rng) * c.size_jitter);
    if (out) {
      a.jitter = true;
      out->centre.x += sx;
      out->centre.y += sy;
      out->radius *= scale;
    }
  }
  cv::Rect2d visible;
  bool have_box = false;
  if (c.occlusion_probability > 0 && rng.uniform() < c.occlusion_probability) {
    const bool top = rng.uniform() < 0.5;
    const double fraction = rng.uniform(0.0, c.occlusion_max_fraction);
    if (out && out->radius > 0) {
      a.occlusion = true;
      out = occlude_circle(*out, fraction, top, &visible);
      have_box = out.has_value();
    }
  }
  if (c.box_probability > 0 && rng.uniform() < c.box_probability) {
    double e[4];
    for (double& v : e) v = bounded_normal(rng) * c.box_edge_jitter_px;
    if (out && out->radius > 0) {
      a.box = true;
      if (!have_box) {
        visible = cv::Rect2d(out->centre.x - out->radius, out->centre.y - out->radius,
                             2.0 * out->radius, 2.0 * out->radius);
      }
      const double x0 = visible.x + e[0], x1 = visible.x + visible.width + e[1];
      const double y0 = visible.y + e[2], y1 = visible.y + visible.height + e[3];
      out = circle_from_box(
          cv::Rect2d(std::min(x0, x1), std::min(y0, y1), std::abs(x1 - x0), std::abs(y1 - y0)));
    }
  }
  if (c.dropout_rate > 0 && rng.uniform() < c.dropout_rate) {
    a.dropout = out.has_value();
    out.reset();
  }
  if (c.false_detection_rate > 0 && rng.uniform() < c.false_detection_rate) {
    const double side = std::min(image.width, image.height);
    const double x = rng.uniform(-0.5, image.width - 0.5);
    const double y = rng.uniform(-0.5, image.height - 0.5);
    const double radius = side * rng.uniform(c.false_radius_min, c.false_radius_max);
    if (side > 0) {
      a.false_detection = true;
      out = Circle{{x, y}, radius};
    }
  }
  if (!line_.empty()) {
    // The ring holds the last latency_frames results; the oldest one leaves now.
    std::optional<Circle> arriving;
    if (filled_ == line_.size()) arriving = line_[head_];
    line_[head_] = out;
    head_ = (head_ + 1) % line_.size();
    filled_ = std::min(filled_ + 1, line_.size());
    out = arriving;
    a.delayed = true;
  }
  if (applied != nullptr) *applied = a;
  return out;
}

}  // namespace seegrasp::vision
