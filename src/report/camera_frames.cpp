#include "seegrasp/report/camera_frames.hpp"

#include <cstdio>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "seegrasp/core/error.hpp"
#include "seegrasp/eval/episode_runner.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/sim/panda.hpp"
#include "seegrasp/vision/circle.hpp"
#include "seegrasp/vision/iconic.hpp"
#include "seegrasp/vision/image_io.hpp"

namespace seegrasp::report {

namespace {

namespace fs = std::filesystem;

constexpr int kScale = 4;

class FrameWriter final : public eval::TickObserver {
 public:
  FrameWriter(fs::path folder, int every) : folder_(std::move(folder)), every_(every) {}

  void on_tick(const eval::TickView& v) override {
    const int tick = ticks_++;
    if (tick % every_ != 0 || v.mask.type() != CV_8UC3) return;
    const cv::Mat& frame = v.mask;
    const int side = frame.rows * kScale;
    cv::Mat out(side, 2 * side, CV_8UC3, cv::Scalar(30, 30, 30));
    cv::Mat left = out(cv::Rect(0, 0, side, side)), right = out(cv::Rect(side, 0, side, side));
    cv::resize(frame, left, left.size(), 0, 0, cv::INTER_NEAREST);
    // Pixel-centre coordinates scale as (x + 0.5) k - 0.5.
    const auto at = [](cv::Point2d p) {
      return cv::Point(static_cast<int>(std::lround((p.x + 0.5) * kScale - 0.5)),
                       static_cast<int>(std::lround((p.y + 0.5) * kScale - 0.5)));
    };
    // The exact silhouette.
    v.world.render_object_mask(mask_);
    cv::resize(mask_, big_mask_, left.size(), 0, 0, cv::INTER_LINEAR);
    cv::threshold(big_mask_, big_mask_, 127, 255, cv::THRESH_BINARY);
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(big_mask_, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    cv::drawContours(left, contours, -1, cv::Scalar(255, 0, 255), 1, cv::LINE_AA);
    // The controller's detection: its input's disc, back in frame pixels.
    const cv::Mat& input = v.controller.last_input();
    cv::Mat grey;
    if (input.channels() == 3) {
      cv::cvtColor(input, grey, cv::COLOR_BGR2GRAY);
    } else {
      grey = input;
    }
    if (const auto disc = vision::circle_from_mask(grey)) {
      const vision::SourceCrop crop = vision::SourceCrop::for_sizes(frame.size(), grey.rows);
      const cv::Point2d centre((disc->centre.x + 0.5) / crop.scale - 0.5 + crop.offset_x,
                               (disc->centre.y + 0.5) / crop.scale - 0.5 + crop.offset_y);
      cv::circle(left, at(centre), static_cast<int>(std::lround(disc->radius / crop.scale * kScale)),
                 cv::Scalar(0, 230, 255), 1, cv::LINE_AA);
    }
    cv::Mat input_bgr;
    if (input.channels() == 1) {
      cv::cvtColor(input, input_bgr, cv::COLOR_GRAY2BGR);
    } else {
      input_bgr = input;
    }
    cv::resize(input_bgr, right, right.size(), 0, 0, cv::INTER_NEAREST);
    char text[160];
    std::snprintf(text, sizeof text, "t %.2f s  %s", v.world.time(), control::to_string(v.command.status));
    cv::putText(left, text, {6, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1,
                cv::LINE_AA);
    cv::putText(right, "controller input", {6, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(0, 230, 255), 1, cv::LINE_AA);
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04d.png", tick);
    vision::write_png(folder_ / name, out);
    ++written_;
  }

  std::size_t written() const { return written_; }

 private:
  fs::path folder_;
  int every_;
  int ticks_ = 0;
  std::size_t written_ = 0;
  cv::Mat mask_, big_mask_;
};

}  // namespace

std::size_t write_camera_frames(const eval::EvalConfig& config, std::uint64_t index,
                                const fs::path& folder, int every) {
  config.validate();
  if (config.perception.camera != eval::CameraKind::Rgb) {
    throw ConfigError("write_camera_frames: the configuration has no colour camera "
                      "(perception.camera = exact)");
  }
  if (every < 1) throw ConfigError("write_camera_frames: every = " + std::to_string(every) +
                                    ": expected an integer >= 1");
  fs::create_directories(folder);
  const sim::RobotDescription robot = sim::panda::load();
  std::shared_ptr<const nn::Model> model;
  if (config.controller == eval::ControllerKind::Policy) {
    model = std::make_shared<const nn::Model>(nn::load_model(config.model));
  }
  eval::EpisodeRunner runner(config, robot, model);
  FrameWriter writer(folder, every);
  runner.run(index, eval::EpisodeOptions{.keep_trace = false, .observer = &writer});
  return writer.written();
}

}  // namespace seegrasp::report
