#include "seegrasp/report/episode_video.hpp"

#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <string>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/vision/mp4_writer.hpp"
#include "seegrasp/eval/episode_runner.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/report/plot.hpp"
#include "seegrasp/sim/panda.hpp"
#include "seegrasp/sim/sphere_renderer.hpp"
#include "seegrasp/vision/target_image.hpp"

namespace seegrasp::report {

namespace {

namespace fs = std::filesystem;
using eval::ControllerKind;
using eval::EpisodeOptions;
using eval::EpisodeResult;
using eval::EpisodeRunner;
using eval::EvalConfig;
using eval::Scenario;
using eval::TickObserver;
using eval::TickView;

constexpr int kExternal = 576;  // px, the external view's side
constexpr int kSide = 288;      // px, the camera and iconic panels' side
constexpr int kBar = 64;        // px, the text bar's height
const cv::Scalar kInk(30, 30, 30);
const cv::Scalar kBallColour(0, 140, 255);  // BGR orange
const cv::Scalar kArmColour(110, 100, 95);
const cv::Scalar kFingerColour(150, 70, 20);

cv::Point pt(const cv::Point2d& p) {
  return {static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y))};
}

class VideoRecorder final : public TickObserver {
 public:
  VideoRecorder(const EvalConfig& config, vision::Mp4Writer& writer)
      : config_(config),
        writer_(writer),
        view_(-50.0, 18.0),
        display_camera_(sim::CameraConfig{.fov_deg = config.fov_deg, .resolution = kSide}),
        frame_(kExternal + kBar, kExternal + kSide, CV_8UC3) {}

  void on_tick(const TickView& v) override {
    if (!map_) fix_viewpoint(v);
    frame_.setTo(cv::Scalar(255, 255, 255));
    cv::Mat external = frame_(cv::Rect(0, 0, kExternal, kExternal));
    draw_external(v, external);
    cv::Mat camera = frame_(cv::Rect(kExternal, 0, kSide, kSide));
    draw_camera(v, camera);
    cv::Mat iconic = frame_(cv::Rect(kExternal, kSide, kSide, kSide));
    draw_iconic(v, iconic);
    cv::Mat bar = frame_(cv::Rect(0, kExternal, kExternal + kSide, kBar));
    draw_bar(v, bar);
    cv::line(frame_, {kExternal, 0}, {kExternal, kExternal}, cv::Scalar(200, 200, 200), 1);
    cv::line(frame_, {kExternal, kSide}, {kExternal + kSide, kSide}, cv::Scalar(200, 200, 200), 1);
    writer_.write(frame_);
    ++frames_;
  }

  int frames() const { return frames_; }

 private:
  // One fixed viewpoint for the whole video: the arm at the start, the ball's whole path, the
  // table around it.
  void fix_viewpoint(const TickView& v) {
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(INFINITY), hi = -lo;
    auto grow = [&](const Eigen::Vector3d& p) {
      const Eigen::Vector2d q = view_.project(p);
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    };
    const auto& links = v.world.description().links();
    for (std::size_t i = 0; i < links.size(); ++i) {
      grow(v.world.base_T_link(static_cast<int>(i)).translation());
    }
    for (double t = 0; t <= config_.approach_time_s(); t += 0.5) {
      const Eigen::Vector3d b = v.world.scene().path.position(t);
      grow(b + Eigen::Vector3d::Constant(0.08));
      grow(b - Eigen::Vector3d::Constant(0.08));
      grow(b + Eigen::Vector3d(0, 0, config_.program.lift_height + 0.08));  // the lift
    }
    for (const Eigen::Vector3d& c : table_corners(v)) grow(c);
    grow(Eigen::Vector3d(0, 0, 0));
    // The margin leaves room for the links' thickness and for the arm rising above its start.
    map_.emplace(lo, hi, cv::Size(kExternal, kExternal), 64);
  }

  std::vector<Eigen::Vector3d> table_corners(const TickView& v) const {
    const sim::TableConfig& table = v.world.scene().table;
    const Eigen::Vector3d n = table.normal();
    const Eigen::Vector3d ball = v.episode.base_p_ball_start;
    const Eigen::Vector3d contact = ball - table.signed_distance(ball) * n;
    Eigen::Vector3d u = Eigen::Vector3d::UnitX() - n.x() * n;
    u.normalize();
    const Eigen::Vector3d w = n.cross(u);
    const double half = 0.25;
    return {contact + half * (u + w), contact + half * (u - w), contact + half * (-u - w),
            contact + half * (-u + w)};
  }

  cv::Point px(const Eigen::Vector3d& p) const { return pt((*map_)(view_.project(p))); }

  void draw_external(const TickView& v, cv::Mat& img) const {
    const bool table = config_.scenario != Scenario::Side;
    if (table) {
      std::vector<Eigen::Vector3d> c = table_corners(v);
      std::vector<cv::Point> polygon;
      for (const Eigen::Vector3d& p : c) polygon.push_back(px(p));
      cv::fillConvexPoly(img, polygon, cv::Scalar(232, 236, 238), cv::LINE_AA);
      for (int i = 1; i < 10; ++i) {
        const double f = i / 10.0;
        cv::line(img, px(c[0] + f * (c[1] - c[0])), px(c[3] + f * (c[2] - c[3])),
                 cv::Scalar(212, 216, 218), 1, cv::LINE_AA);
        cv::line(img, px(c[0] + f * (c[3] - c[0])), px(c[1] + f * (c[2] - c[1])),
                 cv::Scalar(212, 216, 218), 1, cv::LINE_AA);
      }
    }
    // The robot's base plate.
    cv::circle(img, px({0, 0, 0}), static_cast<int>(0.1 * map_->scale), cv::Scalar(200, 200, 200),
               cv::FILLED, cv::LINE_AA);

    const sim::RobotDescription& robot = v.world.description();
    const int thick = std::max(3, static_cast<int>(0.07 * map_->scale));
    for (const sim::Joint& j : robot.joints()) {
      const std::string& child = robot.links()[static_cast<std::size_t>(j.child_link)].name;
      // The fingers, TCP and camera frames: the fingers are drawn below at their opening.
      if (child.find("finger") != std::string::npos || child.find("tcp") != std::string::npos ||
          child.find("camera") != std::string::npos) {
        continue;
      }
      const Eigen::Vector3d a = v.world.base_T_link(j.parent_link).translation();
      const Eigen::Vector3d b = v.world.base_T_link(j.child_link).translation();
      if ((a - b).norm() < 1e-4) continue;
      cv::line(img, px(a), px(b), kArmColour, thick, cv::LINE_AA);
      cv::circle(img, px(b), thick / 2 + 1, cv::Scalar(70, 65, 60), cv::FILLED, cv::LINE_AA);
    }

    // The ball.
    const Eigen::Vector3d ball = v.world.base_p_object();
    const int r = std::max(2, static_cast<int>(std::lround(v.world.object().bounding_radius() * map_->scale)));
    cv::circle(img, px(ball), r, kBallColour, cv::FILLED, cv::LINE_AA);
    cv::circle(img, px(ball), r, cv::Scalar(0, 90, 180), 1, cv::LINE_AA);

    // The camera, its view cone, and the fingers around the TCP (the pads' centre, where the
    // camera mount puts the object at the goal): from their roots 45 mm behind it to their tips
    // 9 mm past it, at the fingers' actual opening.
    const Eigen::Isometry3d& base_T_camera = v.world.base_T_camera();
    const Eigen::Vector3d c = base_T_camera.translation();
    const Eigen::Matrix3d& axes = base_T_camera.linear();
    const Eigen::Vector3d x = axes.col(0), y = axes.col(1), z = axes.col(2);
    const Eigen::Vector3d tcp = v.world.base_T_tcp().translation();
    const double half = 0.06 * std::tan(0.5 * config_.fov_deg * std::numbers::pi / 180.0);
    for (double sx : {-1.0, 1.0}) {
      for (double sy : {-1.0, 1.0}) {
        cv::line(img, px(c), px(c + 0.06 * z + half * (sx * x + sy * y)), cv::Scalar(120, 180, 120),
                 1, cv::LINE_AA);
      }
    }
    const double w = 0.5 * v.world.finger_width() + 0.5 * config_.success.finger_thickness;
    const Eigen::Vector3d palm = tcp - 0.045 * z;
    cv::line(img, px(c), px(palm), kFingerColour, 2, cv::LINE_AA);  // the camera's mount
    for (double side : {-1.0, 1.0}) {
      const Eigen::Vector3d root = palm + side * w * y;
      const Eigen::Vector3d end = tcp + 0.009 * z + side * w * y;
      cv::line(img, px(palm), px(root), kFingerColour, 3, cv::LINE_AA);
      cv::line(img, px(root), px(end), kFingerColour, 3, cv::LINE_AA);
    }
    cv::drawMarker(img, px(v.world.base_p_grasp()), cv::Scalar(0, 0, 200), cv::MARKER_CROSS, 10, 1);
    const bool physical = config_.gripper == sim::WorldConfig::Gripper::Physical;
    cv::putText(img,
                physical ? "external view (simplified: links as lines, object as its bounding "
                           "circle)"
                         : "external view (simplified: links as lines, virtual fingers)",
                {10, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45, kInk, 1, cv::LINE_AA);
  }

  void draw_camera(const TickView& v, cv::Mat& img) {
    const bool colour = v.mask.type() == CV_8UC3;
    if (colour) {
      // The colour camera's own frame, enlarged.
      cv::resize(v.mask, img, img.size(), 0, 0, cv::INTER_NEAREST);
    } else {
      draw_mask(v, img);
    }
    const double centre = 0.5 * (kSide - 1);
    const double radius = vision::TargetImageConfig{}.radius_fraction * kSide;
    cv::circle(img, pt({centre, centre}), static_cast<int>(std::lround(radius)),
               cv::Scalar(90, 220, 90), 1, cv::LINE_AA);
    cv::drawMarker(img, pt({centre, centre}), cv::Scalar(90, 220, 90), cv::MARKER_CROSS, 12, 1);
    cv::putText(img, colour ? "colour camera, target disc" : "camera (object mask), target disc",
                {6, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(235, 235, 235), 1, cv::LINE_AA);
  }

  void draw_mask(const TickView& v, cv::Mat& img) {
    sim::render_object_mask(display_camera_, v.world.object(), v.world.camera_T_object(),
                            display_mask_);
    const cv::Vec3b background(60, 60, 60);
    for (int r = 0; r < kSide; ++r) {
      const std::uint8_t* m = display_mask_.ptr<std::uint8_t>(r);
      cv::Vec3b* out = img.ptr<cv::Vec3b>(r);
      for (int c = 0; c < kSide; ++c) {
        const double a = m[c] / 255.0;
        for (int k = 0; k < 3; ++k) {
          out[c][k] = static_cast<std::uint8_t>((1 - a) * background[k] + a * kBallColour[k]);
        }
      }
    }
  }

  void draw_iconic(const TickView& v, cv::Mat& img) {
    const cv::Mat& input = v.controller.last_input();
    if (input.channels() == 1) {
      cv::cvtColor(input, colour_, cv::COLOR_GRAY2BGR);
    } else {
      input.copyTo(colour_);
    }
    cv::resize(colour_, img, img.size(), 0, 0, cv::INTER_NEAREST);
    cv::putText(img, "iconic input of the controller", {6, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.42,
                cv::Scalar(120, 200, 255), 1, cv::LINE_AA);
  }

  void draw_bar(const TickView& v, cv::Mat& img) const {
    img.setTo(cv::Scalar(245, 245, 245));
    char line[256];
    const eval::EpisodePhase phase =
        v.episode.ticks.empty() ? eval::EpisodePhase::Approach : v.episode.ticks.back().phase;
    std::snprintf(line, sizeof line, "t %5.2f s   %s, %s, %s   %s   status: %s (%s)",
                  v.world.time(), std::string(controller_name(config_.controller)).c_str(),
                  std::string(scenario_name(config_.scenario)).c_str(),
                  std::string(sim::shape_name(v.world.object().kind)).c_str(), eval::to_string(phase),
                  control::to_string(v.command.status), v.command.reason);
    cv::putText(img, line, {10, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.45, kInk, 1, cv::LINE_AA);
    const Eigen::Vector3d vel = v.command.camera_linear_velocity * 1e3;
    const Eigen::Vector3d error =
        v.world.camera_p_grasp_point() - v.world.grasp_distance() * Eigen::Vector3d::UnitZ();
    std::snprintf(line, sizeof line,
                  "v = (%+6.1f, %+6.1f, %+6.1f) mm/s (camera frame)   width %5.1f mm "
                  "(fingers %4.1f, object %4.1f)   to grasp %5.1f mm   pads %4.1f N",
                  vel.x(), vel.y(), vel.z(), v.command.gripper_width * 1e3,
                  v.world.finger_width() * 1e3, v.episode.object_width * 1e3, error.norm() * 1e3,
                  v.world.contacts().grasp_force());
    cv::putText(img, line, {10, 50}, cv::FONT_HERSHEY_SIMPLEX, 0.43, kInk, 1, cv::LINE_AA);
  }

  const EvalConfig& config_;
  vision::Mp4Writer& writer_;
  OrthographicView view_;
  std::optional<ViewportMap> map_;
  sim::PinholeCamera display_camera_;
  cv::Mat display_mask_, colour_;
  cv::Mat frame_;
  int frames_ = 0;
};

}  // namespace

EpisodeResult write_episode_video(const EvalConfig& config, std::uint64_t index,
                                  const fs::path& path) {
  config.validate();
  const sim::RobotDescription robot = sim::panda::load();
  EpisodeRunner runner(config, robot, load_policy_model(config));

  vision::Mp4Writer writer(path, 25.0);
  VideoRecorder recorder(runner.config(), writer);
  EpisodeResult result =
      runner.run(index, EpisodeOptions{.keep_trace = true, .observer = &recorder});
  writer.commit();
  return result;
}

}  // namespace seegrasp::report
