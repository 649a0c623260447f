#include "seegrasp/vision/detector_spec.hpp"

#include "seegrasp/core/error.hpp"
#include "seegrasp/vision/hsv_detector.hpp"

namespace seegrasp::vision {

DetectorSpec parse_detector_spec(std::string_view text, std::string_view where) {
  DetectorSpec spec;
  if (text == "exact") return spec;
  if (text == "hsv") {
    spec.kind = DetectorSpec::Kind::Hsv;
    return spec;
  }
  if (text.starts_with("hsv:")) {
    spec.kind = DetectorSpec::Kind::Hsv;
    spec.hsv = parse_hsv_range(text.substr(4), where);
    return spec;
  }
  if (text.starts_with("onnx:") && text.size() > 5) {
    spec.kind = DetectorSpec::Kind::Onnx;
    spec.onnx = std::filesystem::path(std::string(text.substr(5)));
    return spec;
  }
  throw ConfigError(std::string(where) + " = \"" + std::string(text) +
                    "\": expected exact, hsv, hsv:H1,H2,S,V (OpenCV hue 0-179, S and V minima "
                    "0-255) or onnx:PATH (a YOLOv5/v8 ONNX model)");
}

std::string to_string(const DetectorSpec& spec) {
  switch (spec.kind) {
    case DetectorSpec::Kind::Exact:
      return "exact";
    case DetectorSpec::Kind::Hsv:
      return spec.hsv ? "hsv:" + format_hsv_range(*spec.hsv) : "hsv";
    case DetectorSpec::Kind::Onnx:
      return "onnx:" + spec.onnx.string();
  }
  return "?";
}

}  // namespace seegrasp::vision
