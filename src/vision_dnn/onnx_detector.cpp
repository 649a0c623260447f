#include "seegrasp/vision_dnn/onnx_detector.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::vision_dnn {

void OnnxDetectorConfig::validate() const {
  constexpr const char* where = "OnnxDetectorConfig";
  if (model.empty()) check::fail(where, "model", "\"\"", "the path of an .onnx file");
  if (input_size < 8 || input_size > 4096) {
    check::fail(where, "input_size", input_size, "an integer in [8, 4096] px");
  }
  check::in_range(where, "score_threshold", score_threshold, 0.0, 1.0);
  check::in_range(where, "nms_threshold", nms_threshold, 0.0, 1.0);
  if (class_id < -1) check::fail(where, "class_id", class_id, "a class index >= 0, or -1 for any");
}

namespace {

// Largest model file read (the biggest YOLO exports are ~300 MB).
constexpr std::uintmax_t kMaxModelBytes = std::uintmax_t{1} << 30;

std::string shape_text(const cv::Mat& m) {
  std::ostringstream out;
  out << "[";
  for (int i = 0; i < m.dims; ++i) out << (i ? "," : "") << m.size[i];
  out << "]";
  return out.str();
}

// Where the image sits on the network's square input.
struct Letterbox {
  int left = 0, top = 0;                // px of padding
  double scale_x = 1.0, scale_y = 1.0;  // input px per image px, per axis (after rounding)
};

double iou_free_offset(int size) { return 4.0 * size; }  // separates the classes for NMS

}  // namespace

struct OnnxDetector::Impl {
  OnnxDetectorConfig config;
  cv::dnn::Net net;
  YoloLayout layout = YoloLayout::V5;
  int classes = 0;
  int candidates = 0;
  std::optional<cv::Point2d> previous;
  cv::Mat canvas, resized, blob;

  std::string name() const { return config.model.string(); }

  cv::Mat run(const cv::Mat& input_blob) {
    try {
      net.setInput(input_blob);
      return net.forward().clone();
    } catch (const cv::Exception& e) {
      throw FormatError(name() + ": OpenCV's dnn failed to run the model on a " +
                        std::to_string(config.input_size) + "x" +
                        std::to_string(config.input_size) + " input: " + e.what());
    }
  }

  void learn_layout() {
    const cv::Mat grey(config.input_size, config.input_size, CV_8UC3, cv::Scalar::all(114));
    const cv::Mat out = run(
        cv::dnn::blobFromImage(grey, 1.0 / 255.0, grey.size(), cv::Scalar(), true, false, CV_32F));
    const auto refuse = [&](const std::string& why) {
      throw FormatError(name() + ": output has shape " + shape_text(out) + ": " + why +
                        "; expected YOLOv5's 1 x N x (5 + classes) or YOLOv8's 1 x (4 + classes) "
                        "x N");
    };
    if (out.dims != 3 || out.size[0] != 1) refuse("not a 3-D tensor of batch 1");
    if (out.size[2] > out.size[1]) {
      layout = YoloLayout::V8;
      classes = out.size[1] - 4;
      candidates = out.size[2];
    } else {
      layout = YoloLayout::V5;
      classes = out.size[2] - 5;
      candidates = out.size[1];
    }
    if (classes < 1) refuse("no class scores");
    if (config.class_id >= classes) {
      throw ConfigError("OnnxDetectorConfig.class_id = " + std::to_string(config.class_id) +
                        ": expected -1 or a class below " + std::to_string(classes) + " (" +
                        name() + " has " + std::to_string(classes) + " classes)");
    }
  }

  Letterbox prepare(const cv::Mat& image, vision::ChannelOrder order) {
    const int s = config.input_size;
    const double r =
        std::min(static_cast<double>(s) / image.cols, static_cast<double>(s) / image.rows);
    const int w = std::clamp(static_cast<int>(std::lround(image.cols * r)), 1, s);
    const int h = std::clamp(static_cast<int>(std::lround(image.rows * r)), 1, s);
    Letterbox box;
    box.left = (s - w) / 2;
    box.top = (s - h) / 2;
    box.scale_x = static_cast<double>(w) / image.cols;
    box.scale_y = static_cast<double>(h) / image.rows;
    canvas.create(s, s, CV_8UC3);
    canvas.setTo(cv::Scalar::all(114));
    cv::resize(image, resized, cv::Size(w, h), 0, 0, cv::INTER_LINEAR);
    resized.copyTo(canvas(cv::Rect(box.left, box.top, w, h)));
    // blobFromImage's swapRB turns BGR into the RGB that YOLO models take.
    blob = cv::dnn::blobFromImage(canvas, 1.0 / 255.0, canvas.size(), cv::Scalar(),
                                  order == vision::ChannelOrder::Bgr, false, CV_32F);
    return box;
  }

  std::vector<BoxDetection> decode(const cv::Mat& out, const Letterbox& lb) const {
    const float* data = out.ptr<float>();
    const int n = candidates;
    const int stride = layout == YoloLayout::V5 ? classes + 5 : 1;
    const auto at = [&](int row, int field) {
      return layout == YoloLayout::V5 ? data[static_cast<std::size_t>(row) * stride + field]
                                      : data[static_cast<std::size_t>(field) * n + row];
    };
    const int first_class = layout == YoloLayout::V5 ? 5 : 4;
    std::vector<cv::Rect2d> boxes, offset;
    std::vector<float> scores;
    std::vector<int> ids;
    for (int i = 0; i < n; ++i) {
      int best = -1;
      float best_score = 0.0f;
      for (int k = 0; k < classes; ++k) {
        if (config.class_id >= 0 && k != config.class_id) continue;
        const float v = at(i, first_class + k);
        if (best < 0 || v > best_score) best = k, best_score = v;
      }
      float score = best_score;
      if (layout == YoloLayout::V5) score *= at(i, 4);
      const float cx = at(i, 0), cy = at(i, 1), w = at(i, 2), h = at(i, 3);
      if (!(std::isfinite(score) && std::isfinite(cx) && std::isfinite(cy) && std::isfinite(w) &&
            std::isfinite(h) && w > 0 && h > 0) ||
          score < config.score_threshold) {
        continue;
      }
      // Input px (continuous, the canvas spans [0, S]) -> image px, pixel-centre convention.
      const double x0 = (cx - 0.5 * w - lb.left) / lb.scale_x - 0.5;
      const double y0 = (cy - 0.5 * h - lb.top) / lb.scale_y - 0.5;
      const cv::Rect2d box(x0, y0, w / lb.scale_x, h / lb.scale_y);
      boxes.push_back(box);
      offset.push_back(box +
                       cv::Point2d(best * iou_free_offset(config.input_size) / lb.scale_x, 0));
      scores.push_back(score);
      ids.push_back(best);
    }
    std::vector<int> keep;
    cv::dnn::NMSBoxes(offset, scores, static_cast<float>(config.score_threshold),
                      static_cast<float>(config.nms_threshold), keep);
    std::vector<BoxDetection> result;
    for (int k : keep) result.push_back({boxes[k], scores[k], ids[k]});
    std::stable_sort(
        result.begin(), result.end(),
        [](const BoxDetection& a, const BoxDetection& b) { return a.score > b.score; });
    return result;
  }
};

OnnxDetector::OnnxDetector(const OnnxDetectorConfig& config) : impl_(std::make_unique<Impl>()) {
  config.validate();
  impl_->config = config;
  const std::string bytes = read_file(config.model, kMaxModelBytes);
  try {
    impl_->net = cv::dnn::readNetFromONNX(bytes.data(), bytes.size());
  } catch (const cv::Exception& e) {
    throw FormatError(config.model.string() + ": OpenCV 4.6 could not import it as ONNX (" +
                      e.what() +
                      "); export at opset 12 with a static input shape "
                      "(docs/perception.md)");
  }
  if (impl_->net.empty()) {
    throw FormatError(config.model.string() + ": OpenCV imported no layers from it");
  }
  impl_->net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  impl_->net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  impl_->learn_layout();
}

OnnxDetector::~OnnxDetector() = default;
OnnxDetector::OnnxDetector(OnnxDetector&&) noexcept = default;
OnnxDetector& OnnxDetector::operator=(OnnxDetector&&) noexcept = default;

std::vector<BoxDetection> OnnxDetector::detect_all(const cv::Mat& image,
                                                   vision::ChannelOrder order) {
  if (image.empty() || image.type() != CV_8UC3) {
    throw ConfigError("OnnxDetector: image has type " + cv::typeToString(image.type()) +
                      ", expected a non-empty CV_8UC3 colour image");
  }
  const Letterbox lb = impl_->prepare(image, order);
  return impl_->decode(impl_->run(impl_->blob), lb);
}

vision::DetectorResult OnnxDetector::detect(const vision::CameraFrame& frame) {
  const std::vector<BoxDetection> all = detect_all(frame.image, frame.order);
  vision::DetectorResult r;
  if (all.empty()) {
    r.reason = "no box above the score threshold";
    return r;
  }
  std::size_t pick = 0;
  if (impl_->config.track && impl_->previous) {
    double best = 0.0;
    for (std::size_t i = 0; i < all.size(); ++i) {
      const cv::Rect2d& b = all[i].box;
      const double d =
          cv::norm(cv::Point2d(b.x + b.width / 2, b.y + b.height / 2) - *impl_->previous);
      if (i == 0 || d < best) best = d, pick = i;
    }
  }
  const BoxDetection& b = all[pick];
  r.kind = vision::DetectionKind::Box;
  r.box = b.box;
  r.score = b.score;
  r.class_id = b.class_id;
  r.reason = "detected";
  impl_->previous = cv::Point2d(b.box.x + b.box.width / 2, b.box.y + b.box.height / 2);
  return r;
}

void OnnxDetector::reset() { impl_->previous.reset(); }
void OnnxDetector::track_from(cv::Point2d point) { impl_->previous = point; }

std::string OnnxDetector::describe() const { return "onnx:" + impl_->config.model.string(); }

cv::Mat OnnxDetector::forward(const cv::Mat& blob) { return impl_->run(blob); }
YoloLayout OnnxDetector::layout() const { return impl_->layout; }
int OnnxDetector::classes() const { return impl_->classes; }
const OnnxDetectorConfig& OnnxDetector::config() const { return impl_->config; }

}  // namespace seegrasp::vision_dnn
