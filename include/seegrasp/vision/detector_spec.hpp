#pragma once
// Which detector, as a user writes it on a command line:
//   exact              the simulator's exact silhouette (simulation only)
//   hsv                the HSV segmenter with the caller's default range (in simulation: the
//                      range for the rendered target, sim/appearance.hpp)
//   hsv:H1,H2,S,V      the HSV segmenter with this range (hsv_detector.hpp)
//   onnx:PATH          a YOLO-style ONNX model (seegrasp::vision_dnn)
// vision_dnn/make_detector.hpp turns a spec into a Detector.
// Threading: plain values and pure functions.
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "seegrasp/vision/color_segmentation.hpp"

namespace seegrasp::vision {

struct DetectorSpec {
  enum class Kind { Exact, Hsv, Onnx };
  Kind kind = Kind::Exact;
  std::optional<HsvRange> hsv{};  // Hsv: the range; std::nullopt = the caller's default
  std::filesystem::path onnx{};   // Onnx: the model file
};

// Throws ConfigError naming `where` (e.g. "--detector"), the text and the accepted forms.
DetectorSpec parse_detector_spec(std::string_view text, std::string_view where);
// The spec as text ("exact", "hsv", "hsv:5,25,120,60", "onnx:model.onnx").
std::string to_string(const DetectorSpec& spec);

}  // namespace seegrasp::vision
