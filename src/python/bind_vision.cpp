// seegrasp.Detector: finding the object in a camera frame (vision's Detector interface: the HSV
// segmenter, or a YOLO-style ONNX model through OpenCV's dnn), and its detection as the
// controller's Observation, as `seegrasp servo` does it (servo_session.cpp).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <string>

#include "bindings.hpp"
#include "errors.hpp"
#include "numpy_image.hpp"
#include "seegrasp/control/observation.hpp"
#include "seegrasp/vision/detector_spec.hpp"
#include "seegrasp/vision/hsv_detector.hpp"
#include "seegrasp/vision_dnn/make_detector.hpp"

namespace py = pybind11;

namespace seegrasp::python {
namespace {

vision::ChannelOrder vision_order(const std::string& channels) {
  return parse_channel_order(channels, "channels") == ChannelOrder::Bgr ? vision::ChannelOrder::Bgr
                                                                        : vision::ChannelOrder::Rgb;
}

class PyDetector {
 public:
  explicit PyDetector(std::unique_ptr<vision::Detector> d) : detector_(std::move(d)) {}

  // The frame as the detector reads it (a CV_8UC3 header over the array, or over `storage`).
  vision::DetectorResult detect(const py::array& image, const std::string& channels,
                                std::vector<std::uint8_t>& storage) {
    const cv::Mat frame = mat_from_numpy(image, "camera image", storage);
    size_ = frame.size();
    return detector_->detect({.image = frame, .order = vision_order(channels)});
  }

  py::dict detection(const py::array& image, const std::string& channels) {
    std::vector<std::uint8_t> storage;
    const vision::DetectorResult d = detect(image, channels, storage);
    py::dict out;
    out["kind"] = vision::detection_kind_name(d.kind);
    out["reason"] = std::string(d.reason);
    out["score"] = d.score;
    out["class_id"] = d.class_id;
    out["box"] = d.found() ? py::object(py::make_tuple(d.box.x, d.box.y, d.box.width, d.box.height))
                           : py::object(py::none());
    const auto circle = d.circle();
    out["circle"] = circle
                        ? py::object(py::make_tuple(
                              py::make_tuple(circle->centre.x, circle->centre.y), circle->radius))
                        : py::object(py::none());
    return out;
  }

  control::Observation observe(const py::array& image, const std::string& channels) {
    std::vector<std::uint8_t> storage;
    const vision::DetectorResult d = detect(image, channels, storage);
    const auto circle = d.circle();
    return circle ? control::Observation::from_circle(circle->centre, circle->radius, size_)
                  : control::Observation::none();
  }

  vision::Detector& get() { return *detector_; }

 private:
  std::unique_ptr<vision::Detector> detector_;
  cv::Size size_;
};

}  // namespace

void bind_vision(py::module_& m) {
  py::class_<PyDetector> d(
      m, "Detector",
      "Finds the object in camera frames: Detector(\"hsv:H1,H2,S,V\") (OpenCV's 8-bit HSV: hue "
      "0..179) or Detector(\"onnx:model.onnx\") (a YOLOv5/v8 model). It tracks one stream: one "
      "detector per camera.");
  d.def(py::init(
            [](const std::string& spec, int onnx_input_size, double score_threshold, int class_id) {
              vision_dnn::DetectorOptions options;
              options.onnx.input_size = onnx_input_size;
              options.onnx.score_threshold = score_threshold;
              options.onnx.class_id = class_id;
              const vision::DetectorSpec parsed = vision::parse_detector_spec(spec, "spec");
              py::gil_scoped_release release;
              return PyDetector(vision_dnn::make_detector(parsed, options));
            }),
        py::arg("spec"), py::kw_only(), py::arg("onnx_input_size") = 640,
        py::arg("score_threshold") = 0.25, py::arg("class_id") = -1);
  d.def("detect", &PyDetector::detection, py::arg("image"), py::arg("channels") = "bgr",
        "The detection in an (H, W, 3) uint8 frame: {kind: none|mask|box, reason, score, "
        "class_id, box (x, y, w, h) px, circle ((x, y), r) px}.");
  d.def("observe", &PyDetector::observe, py::arg("image"), py::arg("channels") = "bgr",
        "The frame's detection as the controller's Observation (its circle; none when nothing "
        "was found).");
  d.def(
      "reset", [](PyDetector& self) { self.get().reset(); },
      "Forgets the track (a new video or episode).");
  d.def(
      "track_from",
      [](PyDetector& self, std::array<double, 2> point) {
        self.get().track_from({point[0], point[1]});
      },
      py::arg("point"), "Starts the track at (x, y) px, among look-alikes.");
  d.def("__repr__",
        [](PyDetector& self) { return "seegrasp.Detector(\"" + self.get().describe() + "\")"; });
  m.def(
      "hsv_range_from_sample",
      [](const py::array& image, std::array<int, 4> roi, const std::string& channels) {
        std::vector<std::uint8_t> storage;
        const cv::Mat frame = mat_from_numpy(image, "sample image", storage);
        return vision::format_hsv_range(vision::hsv_range_from_sample(
            frame, {roi[0], roi[1], roi[2], roi[3]}, vision_order(channels)));
      },
      py::arg("image"), py::arg("roi"), py::arg("channels") = "bgr",
      "The \"H1,H2,S,V\" range of the object inside roi (x, y, w, h) of a sample frame, for "
      "Detector(\"hsv:\" + range).");
}

}  // namespace seegrasp::python
