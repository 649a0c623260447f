#include "seegrasp/nn/model_setup.hpp"

#include <cmath>
#include <sstream>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::nn {
namespace {

constexpr const char* kWhere = "ModelSetup";

void fov(const char* field, double value) {
  if (!(std::isfinite(value) && value > 0 && value < 180)) {
    check::fail(kWhere, field, value, "degrees in (0, 180)");
  }
}

}  // namespace

void ModelSetup::validate() const {
  check::positive(kWhere, "gripper_max_width", gripper_max_width);
  fov("camera_fov_deg_min", camera_fov_deg_min);
  fov("camera_fov_deg_max", camera_fov_deg_max);
  if (camera_fov_deg_max < camera_fov_deg_min) {
    std::ostringstream rule;
    rule << ">= camera_fov_deg_min = " << camera_fov_deg_min;
    check::fail(kWhere, "camera_fov_deg_max", camera_fov_deg_max, rule.str());
  }
  if (!(std::isfinite(target_radius_fraction) && target_radius_fraction > 0 &&
        target_radius_fraction <= 0.5)) {
    check::fail(kWhere, "target_radius_fraction", target_radius_fraction, "a number in (0, 0.5]");
  }
  if (!(target_reference_fov_deg == 0.0 ||
        (std::isfinite(target_reference_fov_deg) && target_reference_fov_deg > 0 &&
         target_reference_fov_deg < 180))) {
    check::fail(kWhere, "target_reference_fov_deg", target_reference_fov_deg,
                "0 (a fixed target) or degrees in (0, 180)");
  }
  if (!(std::isfinite(bracket_reach) && bracket_reach >= 0.0 && bracket_reach <= 0.3)) {
    check::fail(kWhere, "bracket_reach", bracket_reach, "0 (per-object mount) or m in (0, 0.3]");
  }
  if (bracket()) {
    if (size_classes < 1) check::fail(kWhere, "size_classes", size_classes, "an integer >= 1");
    check::positive(kWhere, "size_min", size_min);
    if (!(std::isfinite(size_max) && size_max >= size_min)) {
      check::fail(kWhere, "size_max", size_max, ">= size_min = " + std::to_string(size_min));
    }
  }
  if (!(std::isfinite(min_elongation) && min_elongation >= 1.0 && min_elongation <= 20.0)) {
    check::fail(kWhere, "min_elongation", min_elongation, "a ratio in [1, 20]");
  }
  if (width_label != WidthLabel::OpeningFraction) {
    check::fail(kWhere, "width_label", static_cast<int>(width_label), "opening_fraction");
  }
  if (object_width != ObjectWidth::ExtentBetweenPads) {
    check::fail(kWhere, "object_width", static_cast<int>(object_width), "extent_between_pads");
  }
}

std::string ModelSetup::to_string() const {
  std::ostringstream out;
  out << "gripper_max_width " << gripper_max_width << " m (n = 1), width label "
      << width_label_name(width_label) << ", object width " << object_width_name(object_width)
      << ", camera FOV ";
  if (camera_fov_deg_min == camera_fov_deg_max) {
    out << camera_fov_deg_min << " deg";
  } else {
    out << camera_fov_deg_min << "-" << camera_fov_deg_max << " deg";
  }
  out << ", target disc radius " << target_radius_fraction << " x image side";
  if (per_camera_target()) out << ", per camera: at " << target_reference_fov_deg << " deg";
  if (bracket()) {
    out << ", camera bracket " << bracket_reach << " m, " << size_classes << " size classes over "
        << 1e3 * size_min << "-" << 1e3 * size_max << " mm";
  }
  if (iconic_shape != vision::IconicShape::Disc) {
    out << ", iconic " << vision::iconic_shape_name(iconic_shape) << " from elongation "
        << min_elongation;
  }
  return out.str();
}

bool ModelSetup::operator==(const ModelSetup& o) const {
  return gripper_max_width == o.gripper_max_width && width_label == o.width_label &&
         object_width == o.object_width && camera_fov_deg_min == o.camera_fov_deg_min &&
         camera_fov_deg_max == o.camera_fov_deg_max &&
         target_radius_fraction == o.target_radius_fraction &&
         target_reference_fov_deg == o.target_reference_fov_deg &&
         bracket_reach == o.bracket_reach && iconic_shape == o.iconic_shape &&
         (iconic_shape == vision::IconicShape::Disc || min_elongation == o.min_elongation) &&
         (!bracket() || (size_classes == o.size_classes && size_min == o.size_min &&
                         size_max == o.size_max));
}

std::string_view width_label_name(WidthLabel label) {
  switch (label) {
    case WidthLabel::OpeningFraction:
      return "opening_fraction";
  }
  return "?";
}

std::string_view object_width_name(ObjectWidth width) {
  switch (width) {
    case ObjectWidth::ExtentBetweenPads:
      return "extent_between_pads";
  }
  return "?";
}

WidthLabel parse_width_label(std::string_view name, std::string_view where) {
  if (name == width_label_name(WidthLabel::OpeningFraction)) return WidthLabel::OpeningFraction;
  throw ConfigError(std::string(where) + " = \"" + std::string(name) +
                    "\": expected opening_fraction");
}

ObjectWidth parse_object_width(std::string_view name, std::string_view where) {
  if (name == object_width_name(ObjectWidth::ExtentBetweenPads)) {
    return ObjectWidth::ExtentBetweenPads;
  }
  throw ConfigError(std::string(where) + " = \"" + std::string(name) +
                    "\": expected extent_between_pads");
}

}  // namespace seegrasp::nn
