#include "seegrasp/vision_dnn/make_detector.hpp"

#include "seegrasp/core/error.hpp"

namespace seegrasp::vision_dnn {

std::unique_ptr<vision::Detector> make_detector(const vision::DetectorSpec& spec,
                                                const DetectorOptions& options) {
  switch (spec.kind) {
    case vision::DetectorSpec::Kind::Exact:
      return std::make_unique<vision::ExactMaskDetector>();
    case vision::DetectorSpec::Kind::Hsv: {
      if (!spec.hsv && !options.default_hsv) {
        throw ConfigError(
            "detector \"hsv\": no HSV range given: write hsv:H1,H2,S,V (OpenCV hue 0-179, S and "
            "V minima 0-255), e.g. hsv:170,12,120,50 for red; pick one from a sample image with "
            "seegrasp servo --pick-hsv");
      }
      vision::HsvDetectorConfig c = options.hsv;
      c.segmentation.range = spec.hsv ? *spec.hsv : *options.default_hsv;
      return std::make_unique<vision::HsvDetector>(c);
    }
    case vision::DetectorSpec::Kind::Onnx: {
      OnnxDetectorConfig c = options.onnx;
      c.model = spec.onnx;
      return std::make_unique<OnnxDetector>(c);
    }
  }
  throw ConfigError("make_detector: unknown detector kind");
}

}  // namespace seegrasp::vision_dnn
