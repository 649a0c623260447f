// `seegrasp render`: what the eye-in-hand camera sees for one joint configuration and one ball:
// the simulated segmentation mask and the iconic image the network would get, as PNGs, plus a
// JSON summary (poses, the analytic silhouette, the detection, the grasp geometry) on stdout.
// Pure kinematics and rendering: no physics is stepped.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "command.hpp"
#include "number_list.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/sim/appearance.hpp"
#include "seegrasp/sim/camera.hpp"
#include "seegrasp/sim/color_camera.hpp"
#include "seegrasp/sim/kinematics.hpp"
#include "seegrasp/sim/panda.hpp"
#include "seegrasp/sim/robot_description.hpp"
#include "seegrasp/sim/sphere_renderer.hpp"
#include "seegrasp/vision/hsv_detector.hpp"
#include "seegrasp/vision/iconic.hpp"
#include "seegrasp/vision/image_io.hpp"
#include "seegrasp/vision/target_image.hpp"

namespace seegrasp::cli {
namespace {

struct RenderOptions {
  std::string q;
  std::string ball;
  double radius = 0.04;
  double fov_deg = 70.0;
  int size = 224;
  int camera_size = 0;  // 0: same as size
  int channels = 1;
  double target_fraction = 113.0 / 480.0;
  std::filesystem::path urdf;
  std::string camera_link = sim::panda::kCameraLink;
  std::string tcp_link = sim::panda::kTcpLink;
  std::filesystem::path out;
  bool color = false;
  std::uint64_t look_seed = 0;
  int distractors = 0;
  bool vary_lighting = false;
};

nlohmann::json pose_json(const Eigen::Isometry3d& pose) {
  const Eigen::Quaterniond q(pose.linear());
  const Eigen::Vector3d p = pose.translation();
  return {{"position", {p.x(), p.y(), p.z()}}, {"quaternion_xyzw", {q.x(), q.y(), q.z(), q.w()}}};
}

nlohmann::json circle_json(const vision::Circle& c) {
  return {{"centre", {c.centre.x, c.centre.y}}, {"radius", c.radius}};
}

const char* kind_name(sim::SilhouetteKind kind) {
  switch (kind) {
    case sim::SilhouetteKind::Ellipse:
      return "ellipse";
    case sim::SilhouetteKind::Unbounded:
      return "unbounded";
    case sim::SilhouetteKind::Behind:
      return "behind";
    case sim::SilhouetteKind::Inside:
      return "inside";
  }
  return "unknown";
}

Eigen::VectorXd joint_angles(const RenderOptions& o, const sim::RobotDescription& robot,
                             const sim::Kinematics& kin) {
  const std::vector<double> qv = parse_number_list(o.q, "--q");
  if (static_cast<int>(qv.size()) != kin.dof()) {
    throw ConfigError("--q has " + std::to_string(qv.size()) + " values, expected " +
                      std::to_string(kin.dof()) + " joint angles (rad) for robot '" + robot.name() +
                      "'");
  }
  Eigen::VectorXd q(kin.dof());
  for (int i = 0; i < kin.dof(); ++i) {
    q[i] = qv[i];
    if (q[i] < kin.lower()[i] || q[i] > kin.upper()[i]) {
      std::ostringstream msg;
      msg << "--q[" << i << "] = " << q[i] << " rad is outside the limits of joint '"
          << robot.joints()[kin.dof_joint(i)].name << "': [" << kin.lower()[i] << ", "
          << kin.upper()[i] << "]";
      throw ConfigError(msg.str());
    }
  }
  return q;
}

Eigen::Vector3d ball_position(const RenderOptions& o) {
  if (!(std::isfinite(o.radius) && o.radius > 0)) {
    throw ConfigError("--radius = " + std::to_string(o.radius) + ": expected a ball radius > 0 m");
  }
  const std::vector<double> bv = parse_number_list(o.ball, "--ball");
  if (bv.size() != 3) throw ConfigError("--ball needs x,y,z (m, base frame), got " + o.ball);
  return {bv[0], bv[1], bv[2]};
}

// Everything one view is made of, checked before any file is written.
struct View {
  Eigen::VectorXd q;
  Eigen::Isometry3d base_T_camera = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d base_T_tcp = Eigen::Isometry3d::Identity();
  Eigen::Vector3d base_p_ball = Eigen::Vector3d::Zero();
  Eigen::Vector3d camera_p_ball = Eigen::Vector3d::Zero();
  vision::TargetImageConfig target;
  vision::IconicConfig iconic;
  sim::PinholeCamera camera;
  double grasp_distance = 0;
};

View set_up_view(const RenderOptions& o) {
  const sim::RobotDescription robot =
      sim::RobotDescription::load_file(o.urdf.empty() ? sim::panda::urdf_path() : o.urdf);
  const sim::Kinematics kin(robot, o.camera_link);
  View v{.q = joint_angles(o, robot, kin),
         .base_T_camera = Eigen::Isometry3d::Identity(),
         .base_T_tcp = Eigen::Isometry3d::Identity(),
         .base_p_ball = ball_position(o),
         .camera_p_ball = Eigen::Vector3d::Zero(),
         .target = {.radius_fraction = o.target_fraction},
         .iconic = {.size = o.size, .channels = o.channels},
         .camera = sim::PinholeCamera(
             {.fov_deg = o.fov_deg, .resolution = o.camera_size > 0 ? o.camera_size : o.size})};
  v.target.validate();
  v.iconic.validate();
  v.grasp_distance = sim::grasp_distance(o.radius, o.fov_deg, v.target);  // validates the radius
  sim::KinematicState state = kin.make_state();
  kin.forward(v.q, state);
  v.base_T_camera = kin.base_T_link(state, kin.tip_link());
  v.base_T_tcp = kin.base_T_link(state, robot.link_index(o.tcp_link));
  v.camera_p_ball = v.base_T_camera.inverse() * v.base_p_ball;
  return v;
}

nlohmann::json projection_json(const sim::SphereProjection& p) {
  nlohmann::json proj = {{"kind", kind_name(p.kind)}, {"in_view", p.in_view}};
  if (p.kind == sim::SilhouetteKind::Ellipse) {
    proj["centre"] = {p.centre.x, p.centre.y};
    proj["semi_major"] = p.semi_major;
    proj["semi_minor"] = p.semi_minor;
    proj["angle_rad"] = p.angle;
    proj["equal_area_radius"] = p.equal_area_radius;
    proj["centre_projection"] = {p.centre_projection.x, p.centre_projection.y};
    proj["fully_in_view"] = p.fully_in_view;
  }
  return proj;
}

nlohmann::json detection_json(const vision::Detection& det) {
  nlohmann::json d = {{"status", vision::to_string(det.status)}};
  if (det.status != vision::DetectionStatus::Empty &&
      det.status != vision::DetectionStatus::InvalidInput) {
    d["source_circle"] = circle_json(det.source);
    d["iconic_circle"] = circle_json(det.iconic);
  }
  return d;
}

nlohmann::json geometry_json(const RenderOptions& o, const View& v) {
  const Eigen::Vector3d base_p_grasp =
      v.base_T_camera.translation() + v.grasp_distance * v.base_T_camera.linear().col(2);
  nlohmann::json out;
  out["q"] = std::vector<double>(v.q.data(), v.q.data() + v.q.size());
  out["tcp_pose"] = pose_json(v.base_T_tcp);
  out["camera_pose"] = pose_json(v.base_T_camera);
  out["camera"] = {{"fov_deg", o.fov_deg},
                   {"resolution", v.camera.resolution()},
                   {"focal_px", v.camera.focal_px()}};
  const Eigen::Vector3d& b = v.base_p_ball;
  const Eigen::Vector3d& c = v.camera_p_ball;
  out["ball"] = {{"radius", o.radius},
                 {"position_base", {b.x(), b.y(), b.z()}},
                 {"position_camera", {c.x(), c.y(), c.z()}},
                 {"distance", c.norm()}};
  out["target_circle"] = circle_json(vision::target_circle(o.size, v.target));
  out["grasp"] = {{"distance", v.grasp_distance},
                  {"point_base", {base_p_grasp.x(), base_p_grasp.y(), base_p_grasp.z()}},
                  {"ball_offset_m", (b - base_p_grasp).norm()}};
  return out;
}

// The colour camera's view of the same scene, and what the HSV detector finds in it.
void render_colour(const RenderOptions& o, const View& v, nlohmann::json& out) {
  sim::AppearanceConfig look;
  look.distractors_min = look.distractors_max = o.distractors;
  look.vary_lighting = o.vary_lighting;
  Rng rng = Rng::for_item(o.look_seed, 0);
  const sim::ColorScene scene =
      sim::draw_appearance(look, sim::TableConfig{}, v.base_p_ball, o.radius, rng);
  sim::ColorRenderer renderer;
  cv::Mat color;
  renderer.render(v.camera, v.base_T_camera, scene, rng, color);
  const vision::HsvRange range = sim::target_hsv_range(look);
  vision::HsvDetector detector(
      {.segmentation = {.range = range, .fill_holes = true, .convex_hull = true}});
  const vision::DetectorResult found = detector.detect({.image = color});
  const std::filesystem::path color_path = o.out / "color.png", hsv_path = o.out / "hsv_mask.png";
  vision::write_png(color_path, color);
  vision::write_png(hsv_path, found.mask);
  nlohmann::json h = {{"range", vision::format_hsv_range(range)},
                      {"reason", found.reason},
                      {"distractors", scene.bodies.size() - 1}};
  if (const auto c = found.circle()) h["circle"] = circle_json(*c);
  out["hsv_detection"] = h;
  out["files"]["color"] = color_path.string();
  out["files"]["hsv_mask"] = hsv_path.string();
}

void run_render(const RenderOptions& o) {
  const View v = set_up_view(o);
  cv::Mat mask, iconic, target_img;
  const sim::SphereProjection p =
      sim::render_sphere_mask(v.camera, v.camera_p_ball, o.radius, mask);
  const vision::Detection det = vision::render_iconic_from_mask(mask, v.iconic, iconic);
  vision::render_target_image(v.iconic, v.target, target_img);

  std::filesystem::create_directories(o.out);
  const std::filesystem::path mask_path = o.out / "mask.png", iconic_path = o.out / "iconic.png",
                              target_path = o.out / "target.png";
  vision::write_png(mask_path, mask);
  vision::write_png(iconic_path, iconic);
  vision::write_png(target_path, target_img);

  nlohmann::json out = geometry_json(o, v);
  out["projection"] = projection_json(p);
  out["detection"] = detection_json(det);
  out["files"] = {{"mask", mask_path.string()},
                  {"iconic", iconic_path.string()},
                  {"target", target_path.string()}};
  if (o.color) render_colour(o, v, out);
  std::printf("%s\n", out.dump(2).c_str());
}

}  // namespace

void add_render_command(CLI::App& app) {
  auto o = std::make_shared<RenderOptions>();
  auto* cmd = app.add_subcommand(
      "render",
      "Show what the eye-in-hand camera sees: for joint angles --q and a ball at --ball, write "
      "DIR/mask.png (the simulated anti-aliased segmentation mask at the camera resolution), "
      "DIR/iconic.png (the network's input: the iconic disc made from that mask) and "
      "DIR/target.png (the fixed target image), and print JSON with the TCP and camera poses "
      "(base frame, quaternion x,y,z,w), the ball's analytic silhouette, the detection and the "
      "grasp distance. Kinematics only: no physics is simulated.");
  cmd->add_option("--q", o->q, "Joint angles in rad, comma-separated (7 for the Panda)")
      ->required();
  cmd->add_option("--ball", o->ball, "Ball centre x,y,z in m, robot base frame")->required();
  cmd->add_option("--radius", o->radius, "Ball radius in m")->default_val(0.04);
  cmd->add_option("--fov", o->fov_deg,
                  "Camera field of view in degrees, across the square image, in (0, 180)")
      ->default_val(70.0);
  cmd->add_option("--size", o->size, "Iconic image size in px (the network input), 8-4096")
      ->default_val(224);
  cmd->add_option("--camera-size", o->camera_size,
                  "Camera (mask) resolution in px; 0 = the same as --size")
      ->default_val(0);
  cmd->add_option("--channels", o->channels, "Iconic image channels: 1 (gray) or 3")
      ->default_val(1)
      ->check(CLI::IsMember({1, 3}));
  cmd->add_option("--target-fraction", o->target_fraction,
                  "Target disc radius as a fraction of the image side (the paper's 113/480)")
      ->default_val(113.0 / 480.0);
  cmd->add_option("--urdf", o->urdf, "Robot URDF; default: the bundled franka_panda.urdf");
  cmd->add_option("--camera-link", o->camera_link, "URDF link of the camera frame")
      ->default_val(std::string(sim::panda::kCameraLink));
  cmd->add_option("--tcp-link", o->tcp_link, "URDF link reported as the TCP")
      ->default_val(std::string(sim::panda::kTcpLink));
  cmd->add_option("--out", o->out, "Output folder (created if missing)")->required();
  cmd->add_flag("--color", o->color,
                "Also render the colour camera (DIR/color.png: table, lit ball, distractors, "
                "sensor noise) and the HSV detector's mask on it (DIR/hsv_mask.png), with the "
                "range evaluation uses for the simulated ball");
  cmd->add_option("--look-seed", o->look_seed,
                  "Seed of the colour scene's look (colours, table, light, noise); default 0");
  cmd->add_option("--distractors", o->distractors,
                  "Distractor objects on the table around the ball, for --color (default 0)")
      ->check(CLI::Range(0, 8));
  cmd->add_flag("--vary-lighting", o->vary_lighting,
                "Draw the light's direction and strength and the exposure from --look-seed");
  cmd->callback([o] { run_render(*o); });
}

}  // namespace seegrasp::cli
