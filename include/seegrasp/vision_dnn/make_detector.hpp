#pragma once
// A Detector from a DetectorSpec (vision/detector_spec.hpp): the one place that knows every
// implementation, here because the ONNX one lives in this library.
#include <memory>
#include <optional>

#include "seegrasp/vision/detector.hpp"
#include "seegrasp/vision/detector_spec.hpp"
#include "seegrasp/vision/hsv_detector.hpp"
#include "seegrasp/vision_dnn/onnx_detector.hpp"

namespace seegrasp::vision_dnn {

struct DetectorOptions {
  // The range a bare "hsv" uses; without one a bare "hsv" is refused.
  std::optional<vision::HsvRange> default_hsv;
  // The HSV detector's settings other than the range.
  vision::HsvDetectorConfig hsv{};
  // The ONNX detector's settings other than the model (its `model` field is ignored).
  OnnxDetectorConfig onnx{};
};

// Throws ConfigError for a bare "hsv" without default_hsv or bad settings, and what the
// OnnxDetector constructor throws for an ONNX model.
std::unique_ptr<vision::Detector> make_detector(const vision::DetectorSpec& spec,
                                                const DetectorOptions& options = {});

}  // namespace seegrasp::vision_dnn
