// `seegrasp servo`: the integrator's bench test. The detector and the controller run frame by
// frame on real images (a photo, a video file or a live camera) and the tool writes what the
// robot would be commanded: per-frame JSON and an annotated image or video (servo/annotation.hpp).
// Nothing is sent to a robot.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <string>
#include <vector>

#include "command.hpp"
#include "vocabulary.hpp"
#include "detector_options.hpp"
#include "number_list.hpp"
#include "seegrasp/control/controller.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/warning.hpp"
#include "seegrasp/servo/annotation.hpp"
#include "seegrasp/servo/servo_session.hpp"
#include "seegrasp/vision/detector_spec.hpp"
#include "seegrasp/vision/hsv_detector.hpp"
#include "seegrasp/vision/image_io.hpp"
#include "seegrasp/vision_dnn/make_detector.hpp"

namespace seegrasp::cli {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

struct ServoOptions {
  fs::path model, image, video, annotated, json;
  int camera_device = -1;
  std::string detector;
  std::string pick_hsv;
  double object_width = control::ControllerConfig{}.object_width;
  double fov = 0.0;  // 0: the model's (the middle of its range for a per-camera-target model)
  int frames = 0;  // 0: every frame of a video; the camera's default below
  double fps = 0;  // 0: the video's own, 25 for a camera
  vision_dnn::OnnxDetectorConfig onnx;  // --detector-input, -score, -nms, -class
};

constexpr int kCameraFrames = 250;     // 10 s at 25 Hz
constexpr int kMaxDroppedInARow = 25;  // 1 s of a 25 Hz stream

Json command_json(const control::Command& c) {
  return {{"vx", c.camera_linear_velocity.x()},
          {"vy", c.camera_linear_velocity.y()},
          {"vz", c.camera_linear_velocity.z()},
          {"width", c.gripper_width}};
}

const char* kind_name(vision::DetectionKind k) {
  switch (k) {
    case vision::DetectionKind::None:
      return "none";
    case vision::DetectionKind::Mask:
      return "mask";
    case vision::DetectionKind::Box:
      return "box";
  }
  return "?";
}

Json frame_json(const servo::ServoFrame& f) {
  Json d = {{"found", f.kind != vision::DetectionKind::None},
            {"kind", kind_name(f.kind)},
            {"reason", f.detection_reason}};
  if (f.circle) {
    d["circle"] = {{"centre", {f.circle->centre.x, f.circle->centre.y}},
                   {"radius", f.circle->radius}};
  }
  if (f.kind != vision::DetectionKind::None) {
    d["box"] = {f.box.x, f.box.y, f.box.width, f.box.height};
    d["score"] = f.score;
    if (f.class_id >= 0) d["class"] = f.class_id;
  }
  Json j = {{"index", f.index},
            {"time_s", f.time_s},
            {"detection", d},
            {"command", command_json(f.command)},
            {"status", control::to_string(f.command.status)},
            {"reason", f.command.reason}};
  if (f.steady) {
    j["steady_command"] = command_json(*f.steady);
    j["steady_status"] = control::to_string(f.steady->status);
    j["steady_reason"] = f.steady->reason;
    j["steady_ticks"] = f.settle_ticks;
  }
  return j;
}

// An MP4 written to a temporary name beside the target (VideoWriter picks the container from the
// extension, so it keeps ".mp4") and renamed onto it when complete.
class Mp4Output {
 public:
  explicit Mp4Output(fs::path path, double fps) : path_(std::move(path)), fps_(fps) {
    const fs::path folder = path_.parent_path().empty() ? fs::path(".") : path_.parent_path();
    temporary_ =
        folder / ("." + path_.stem().string() + ".tmp-" + std::to_string(::getpid()) + ".mp4");
  }
  ~Mp4Output() {
    if (writer_.isOpened()) writer_.release();
    if (!committed_) {
      std::error_code ec;
      fs::remove(temporary_, ec);
    }
  }
  void write(const cv::Mat& frame) {
    if (!writer_.isOpened()) {
      for (const char* codec : {"avc1", "mp4v"}) {
        writer_.open(temporary_.string(), cv::CAP_FFMPEG,
                     cv::VideoWriter::fourcc(codec[0], codec[1], codec[2], codec[3]), fps_,
                     frame.size());
        if (writer_.isOpened()) break;
      }
      if (!writer_.isOpened()) {
        throw FileError(path_.string() +
                        ": could not open a video writer (OpenCV's FFmpeg "
                        "backend, codec avc1 or mp4v)");
      }
      size_ = frame.size();
    }
    if (frame.size() != size_) {
      throw FormatError(path_.string() + ": frame size changed within the video");
    }
    writer_.write(frame);
    ++frames_;
  }
  void commit() {
    writer_.release();
    std::error_code ec;
    if (frames_ == 0 || fs::file_size(temporary_, ec) == 0 || ec) {
      throw FileError(path_.string() + ": the video writer produced no data");
    }
    commit_file(temporary_, path_);
    committed_ = true;
  }

 private:
  fs::path path_, temporary_;
  double fps_;
  cv::VideoWriter writer_;
  cv::Size size_;
  int frames_ = 0;
  bool committed_ = false;
};

cv::Rect parse_roi(const std::string& text) {
  const std::vector<double> v = parse_number_list(text, "--pick-hsv");
  if (v.size() != 4 || v[2] < 1 || v[3] < 1) {
    throw ConfigError("--pick-hsv = \"" + text +
                      "\": expected X,Y,W,H in pixels (a region on the object, W and H >= 1)");
  }
  return cv::Rect(static_cast<int>(v[0]), static_cast<int>(v[1]), static_cast<int>(v[2]),
                  static_cast<int>(v[3]));
}

void run_servo(const ServoOptions& o) {
  const int sources = !o.image.empty() + !o.video.empty() + (o.camera_device >= 0);
  if (sources != 1) {
    throw ConfigError("give exactly one of --image, --video and --camera-device (got " +
                      std::to_string(sources) + ")");
  }
  const bool still = !o.image.empty();
  if (!o.annotated.empty()) {
    const std::string ext = o.annotated.extension().string();
    if (still && ext != ".png") {
      throw ConfigError("--annotated = " + o.annotated.string() + ": for --image expected a .png file");
    }
    if (!still && ext != ".mp4") {
      throw ConfigError("--annotated = " + o.annotated.string() +
                        ": for --video or --camera-device expected an .mp4 file");
    }
  }
  if (!o.pick_hsv.empty() && !still) throw ConfigError("--pick-hsv needs --image");

  // The detector: from --detector, or the range picked from the image.
  cv::Mat photo;
  if (still) photo = vision::read_image_bgr(o.image);
  std::optional<vision::HsvRange> picked;
  if (!o.pick_hsv.empty()) {
    picked = vision::hsv_range_from_sample(photo, parse_roi(o.pick_hsv));
    std::printf("picked HSV range: hsv:%s\n", vision::format_hsv_range(*picked).c_str());
  }
  if (o.detector.empty() && !picked) {
    throw ConfigError(
        "--detector is required (hsv:H1,H2,S,V or onnx:PATH), or --pick-hsv with "
        "--image to take the range from the image");
  }
  const vision::DetectorSpec spec =
      o.detector.empty() ? vision::DetectorSpec{.kind = vision::DetectorSpec::Kind::Hsv}
                         : vision::parse_detector_spec(o.detector, "--detector");
  if (spec.kind == vision::DetectorSpec::Kind::Exact) {
    throw ConfigError(
        "--detector exact is the simulator's silhouette: on real images use "
        "hsv:H1,H2,S,V or onnx:PATH");
  }
  vision_dnn::DetectorOptions options;
  options.default_hsv = picked;
  options.onnx = o.onnx;
  std::unique_ptr<vision::Detector> detector = vision_dnn::make_detector(spec, options);

  control::ControllerConfig cc;
  cc.object_width = o.object_width;
  if (o.fov > 0) cc.camera_fov_deg = o.fov;  // unset: the middle of the model's range
  control::Controller controller = control::Controller::load(o.model.string(), cc);
  const double max_speed = controller.config().max_speed;
  const cv::Mat target = controller.target_image().clone();
  servo::ServoSession session(std::move(controller), std::move(detector));
  // A picked region also says which object: the track starts there.
  if (!o.pick_hsv.empty()) {
    const cv::Rect roi = parse_roi(o.pick_hsv);
    session.detector().track_from({roi.x + (roi.width - 1) / 2.0, roi.y + (roi.height - 1) / 2.0});
  }

  Json report = {{"model", o.model.string()},
                 {"detector", session.detector().describe()},
                 {"object_width_m", o.object_width},
                 {"frames", Json::array()}};
  const double period = session.controller().config().period_s;

  if (still) {
    servo::ServoFrame f = session.process(photo, period);
    session.settle(f);
    report["source"] = {{"image", o.image.string()}, {"width", photo.cols}, {"height", photo.rows}};
    report["frames"].push_back(frame_json(f));
    const control::Command& s = *f.steady;
    std::printf(
        "frame 0: detection %s; first tick %s; settled after %d ticks: v = (%+.3f, %+.3f, "
        "%+.3f) m/s, width %.4f m, %s (%s)\n",
        f.detection_reason, control::to_string(f.command.status), f.settle_ticks,
        s.camera_linear_velocity.x(), s.camera_linear_velocity.y(), s.camera_linear_velocity.z(), s.gripper_width,
        control::to_string(s.status), s.reason);
    if (!o.annotated.empty()) {
      vision::write_png(o.annotated, servo::annotate(photo, f, target, max_speed));
      std::printf("annotated: %s\n", o.annotated.c_str());
    }
  } else {
    cv::VideoCapture capture;
    if (!o.video.empty()) {
      if (!fs::is_regular_file(o.video)) throw FileError(o.video.string() + ": no such file");
      capture.open(o.video.string(), cv::CAP_FFMPEG);
    } else {
      capture.open(o.camera_device, cv::CAP_V4L2);
    }
    const std::string name =
        o.video.empty() ? "camera " + std::to_string(o.camera_device) : o.video.string();
    if (!capture.isOpened()) throw FileError(name + ": OpenCV could not open it for reading");
    // The size the stream declares, checked before its first frame is decoded: the same limit
    // as every image file (vision/image_io.hpp).
    const double declared_w = capture.get(cv::CAP_PROP_FRAME_WIDTH);
    const double declared_h = capture.get(cv::CAP_PROP_FRAME_HEIGHT);
    if (!(declared_w >= 1 && declared_h >= 1 && declared_w <= vision::kMaxImageSide &&
          declared_h <= vision::kMaxImageSide)) {
      throw FormatError(name + ": frames are " + std::to_string(declared_w) + "x" +
                        std::to_string(declared_h) + " according to the stream, expected sides in " +
                        "[1, " + std::to_string(vision::kMaxImageSide) + "]; refused before decoding");
    }
    double fps = o.fps;
    if (fps <= 0) fps = o.video.empty() ? 25.0 : capture.get(cv::CAP_PROP_FPS);
    if (!(fps > 0 && fps < 1000)) fps = 25.0;
    const int limit = o.frames > 0 ? o.frames : (o.video.empty() ? kCameraFrames : 0);
    std::optional<Mp4Output> video;
    if (!o.annotated.empty()) video.emplace(o.annotated, fps);
    report["source"] = {{o.video.empty() ? "camera" : "video", name}, {"fps", fps}};
    cv::Mat frame;
    int n = 0, detected = 0;
    auto last = std::chrono::steady_clock::now();
    // A frame that cannot be decoded, or changes size, is dropped with a warning and the stream
    // goes on; kMaxDroppedInARow in a row end it.
    const cv::Size frame_size(static_cast<int>(declared_w), static_cast<int>(declared_h));
    int dropped = 0, dropped_in_a_row = 0;
    const auto next_frame = [&]() {
      while (dropped_in_a_row < kMaxDroppedInARow) {
        const bool got = capture.read(frame);
        if (got && !frame.empty() && frame.size() == frame_size) {
          dropped_in_a_row = 0;
          return true;
        }
        const double position = capture.get(cv::CAP_PROP_POS_FRAMES);
        const double count = capture.get(cv::CAP_PROP_FRAME_COUNT);
        if (!got && (o.video.empty() || !(position < count))) return false;  // the end
        ++dropped;
        ++dropped_in_a_row;
        warn(name + ": frame " + std::to_string(n + dropped) + (got && !frame.empty()
                 ? " is " + std::to_string(frame.cols) + "x" + std::to_string(frame.rows) +
                       ", not the stream's " + std::to_string(frame_size.width) + "x" +
                       std::to_string(frame_size.height)
                 : " could not be decoded") + ": dropped");
      }
      return false;
    };
    while ((limit == 0 || n < limit) && next_frame()) {
      if (frame.type() != CV_8UC3) {
        cv::Mat bgr;
        cv::cvtColor(frame, bgr, frame.channels() == 1 ? cv::COLOR_GRAY2BGR : cv::COLOR_BGRA2BGR);
        frame = bgr;
      }
      // A file's frames are 1 / fps apart; a live camera's as they arrive.
      const auto now = std::chrono::steady_clock::now();
      const double dt =
          o.video.empty() && n > 0 ? std::chrono::duration<double>(now - last).count() : 1.0 / fps;
      last = now;
      const servo::ServoFrame f = session.process(frame, dt);
      detected += f.circle.has_value();
      report["frames"].push_back(frame_json(f));
      if (video) video->write(servo::annotate(frame, f, target, max_speed));
      ++n;
    }
    if (n == 0) throw FormatError(name + ": no frame could be read");
    if (video) {
      video->commit();
      std::printf("annotated: %s (%d frames)\n", o.annotated.c_str(), n);
    }
    std::printf("%d frames, %d with a detection, %d dropped\n", n, detected, dropped);
    report["dropped_frames"] = dropped;
  }
  if (!o.json.empty()) {
    write_json_output(o.json, report.dump(1) + "\n");
  }
}

}  // namespace

void add_servo_command(CLI::App& app) {
  auto o = std::make_shared<ServoOptions>();
  auto* cmd = app.add_subcommand(
      "servo",
      "Bench test on real images: run the detector and the controller frame by frame on a photo, "
      "a video or a camera and write what the robot would be commanded (camera-frame velocity "
      "in m/s, gripper width in m, status) as JSON and as an annotated image or video. For a "
      "photo the frame also gets steady_command: the command once the motion limiter has "
      "converged on it. Nothing is sent to a robot (docs/perception.md)");
  cmd->add_option("--model", o->model, "Model file (seegrasp train's model.safetensors)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--image", o->image, "A photo (PNG or JPEG)")->check(CLI::ExistingFile);
  cmd->add_option("--video", o->video, "A video file (anything OpenCV's FFmpeg backend reads)");
  cmd->add_option("--camera-device", o->camera_device,
                  "A V4L2 camera by index (0 = /dev/video0)")
      ->check(CLI::Range(0, 63));
  cmd->add_option("--detector", o->detector,
                  "hsv:H1,H2,S,V (OpenCV HSV: hue H1..H2 in 0-179, wrapping when H1 > H2 as for "
                  "red; saturation >= S, value >= V) or onnx:PATH (a YOLOv5/v8 ONNX model, "
                  "static input, opset <= 12 for OpenCV 4.6)");
  cmd->add_option("--pick-hsv", o->pick_hsv,
                  "With --image: take the HSV range from the region X,Y,W,H (px) on the object "
                  "and print it; used as the detector unless --detector is given, and the "
                  "object nearest the region is the one followed");
  cmd->add_option("--object-width", o->object_width,
                  "Width of the object (m) the gripper closes to on convergence " +
                      default_text(o->object_width))
      ->check(CLI::PositiveNumber);
  cmd->add_option("--fov", o->fov,
                  "Your camera's FOV across the square crop, deg: picks the target disc of a "
                  "model trained with per-camera targets (seegrasp generate --robust; default the "
                  "middle of its FOV range); a fixed-target model ignores it")
      ->check(CLI::Range(1.0, 179.0));
  cmd->add_option("--annotated", o->annotated,
                  "The frames with what the controller saw and commanded: .png for --image, .mp4 "
                  "for --video/--camera-device (written atomically)");
  cmd->add_option("--json", o->json, "Per-frame JSON report to FILE (written atomically); - "
                                     "prints it");
  cmd->add_option("--frames", o->frames,
                  "Frames to process (default: every frame of a video, 250 from a camera)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--fps", o->fps,
                  "Frame rate for the controller's time step (default: the video's, 25 for a "
                  "camera; a camera's frames are timed as they arrive)")
      ->check(CLI::NonNegativeNumber);
  add_onnx_detector_options(cmd, o->onnx);
  auto retired = std::make_shared<RetiredOptions>(cmd);
  retired->add("--out", "use --annotated FILE (.png or .mp4; --out names a run folder)");
  retired->add("--camera", "use --camera-device N (--camera names the simulated camera's kind)");
  cmd->callback([o, retired] {
    retired->refuse_given();
    run_servo(*o);
  });
}

}  // namespace seegrasp::cli
