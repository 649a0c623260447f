#pragma once
// A YOLO-style detector the user brings as an ONNX file, run through OpenCV's dnn module: the
// paper's detector (YOLO boxes) for integrators who have one. A library of its own
// (seegrasp::vision_dnn) so that the controller never links OpenCV's dnn.
//
//   image (any size, BGR or RGB)
//     -> letterbox: scaled by r = min(S / w, S / h) to round(w r) x round(h r), centred on an
//        S x S canvas of grey 114 (YOLOv5's), RGB, values / 255, NCHW float
//     -> the network
//     -> rows decoded from either layout (told apart by shape, as Ultralytics' examples do):
//          YOLOv5  1 x N x (5 + C): cx, cy, w, h (input px), objectness, C class scores;
//                  score = objectness x best class score
//          YOLOv8  1 x (4 + C) x N: the same without objectness, channel-major; score = best class
//     -> rows below score_threshold dropped, the class filter applied
//     -> non-maximum suppression per class (IoU > nms_threshold)
//     -> boxes back in image px (vision/circle.hpp's pixel-centre convention)
// The detection reported is the highest-scoring box, or with `track` the kept box nearest the
// previous detection.
//
// What OpenCV 4.6 (Debian 12) can load: static input shapes only, and exports at opset 12 for
// YOLOv5 (its head's uneven split gives wrong numbers from opset 13 without an error) and at
// opset <= 12 without Tensor.chunk for YOLOv8 (its head fails to import otherwise): see
// docs/perception.md. Load a provided model in a test and compare its output with a reference.
//
// Errors: the constructor throws FileError (missing or unreadable file), FormatError naming the
// file (not an ONNX model OpenCV can import, or an output that is neither layout) and ConfigError
// (a bad config). detect() throws ConfigError for an empty or non-colour image only.
// Threading: one OnnxDetector per thread (cv::dnn::Net is not reentrant).
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "seegrasp/vision/detector.hpp"

namespace seegrasp::vision_dnn {

struct OnnxDetectorConfig {
  std::filesystem::path model{};  // .onnx file
  int input_size = 640;           // px, the model's square input side (static), in [8, 4096]
  double score_threshold = 0.25;  // in [0, 1]
  double nms_threshold = 0.45;    // IoU above which the lower-scoring box is dropped, in [0, 1]
  int class_id = -1;              // keep only this class; -1: every class
  bool track = true;              // the kept box nearest the previous detection
  // Throws ConfigError naming the field.
  void validate() const;
};

enum class YoloLayout { V5, V8 };

struct BoxDetection {
  cv::Rect2d box;  // px, in the input image
  double score = 0.0;
  int class_id = 0;
};

class OnnxDetector final : public vision::Detector {
 public:
  // Loads the model and runs it once on a grey image to learn its output layout.
  explicit OnnxDetector(const OnnxDetectorConfig& config);
  ~OnnxDetector() override;
  OnnxDetector(OnnxDetector&&) noexcept;
  OnnxDetector& operator=(OnnxDetector&&) noexcept;

  vision::DetectorResult detect(const vision::CameraFrame& frame) override;
  void reset() override;
  void track_from(cv::Point2d point) override;
  std::string describe() const override;

  // Every box kept after the threshold, the class filter and NMS, best first.
  std::vector<BoxDetection> detect_all(const cv::Mat& image, vision::ChannelOrder order);
  // The network's raw output for an already prepared input blob (1 x 3 x S x S float, RGB in
  // [0, 1]): for comparing with the exporter's numbers.
  cv::Mat forward(const cv::Mat& blob);

  YoloLayout layout() const;
  int classes() const;
  const OnnxDetectorConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace seegrasp::vision_dnn
