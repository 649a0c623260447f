#include "seegrasp/eval/perception.hpp"

#include <cmath>
#include <sstream>

#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/vision_dnn/make_detector.hpp"

namespace seegrasp::eval {

std::string_view camera_name(CameraKind kind) {
  return kind == CameraKind::Rgb ? "rgb" : "exact";
}

std::string_view default_detector(CameraKind kind) {
  return kind == CameraKind::Rgb ? "hsv" : "exact";
}

CameraKind parse_camera(std::string_view name, std::string_view where) {
  if (name == "exact") return CameraKind::Exact;
  if (name == "rgb") return CameraKind::Rgb;
  throw ConfigError(std::string(where) + " = \"" + std::string(name) +
                    "\": expected exact (the exact silhouette) or rgb (the colour camera)");
}

void PerceptionConfig::validate() const {
  if (camera == CameraKind::Exact && detector.kind != vision::DetectorSpec::Kind::Exact) {
    throw ConfigError("PerceptionConfig.detector = " + vision::to_string(detector) +
                      ": an image detector needs the colour camera (camera = rgb)");
  }
  const bool scene_varied = appearance.distractors_max > 0 || appearance.vary_lighting ||
                            appearance.vary_sensor;
  if (scene_varied && camera != CameraKind::Rgb) {
    throw ConfigError("PerceptionConfig.appearance: distractors, varied lighting and sensor "
                      "change the colour camera's scene: expected camera = rgb");
  }
  appearance.validate();
  noise.validate();
  if (!(std::isfinite(noise_scale) && noise_scale >= 0)) {
    throw ConfigError("PerceptionConfig.noise_scale = " + std::to_string(noise_scale) +
                      ": expected a finite number >= 0");
  }
}

std::string PerceptionConfig::describe() const {
  std::ostringstream out;
  const vision::DetectorSpec shown =
      detector.kind == vision::DetectorSpec::Kind::Hsv && !detector.hsv
          ? vision::DetectorSpec{.kind = detector.kind, .hsv = sim::target_hsv_range(appearance)}
          : detector;
  out << "camera " << camera_name(camera) << ", detector " << vision::to_string(shown);
  if (camera == CameraKind::Rgb) {
    out << ", distractors " << appearance.distractors_min << "-" << appearance.distractors_max
        << (appearance.vary_lighting ? ", lighting varied" : "")
        << (appearance.vary_sensor ? ", sensor varied" : "");
  }
  out << ", noise ";
  const vision::DetectionNoiseConfig applied = vision::scaled(noise, noise_scale);
  if (!applied.any()) {
    out << "none";
  } else {
    const vision::DetectionNoiseConfig off;
    bool first = true;
    for (const auto& [name, value] : vision::noise_fields(applied)) {
      for (const auto& [n0, v0] : vision::noise_fields(off)) {
        if (n0 == name && v0 != value) {
          out << (first ? "" : ",") << name << "=" << value;
          first = false;
        }
      }
    }
  }
  return out.str();
}

namespace {

std::uint64_t stream(std::uint64_t seed, std::uint64_t salt) {
  std::uint64_t state = seed ^ salt;
  return splitmix64(state);
}

constexpr std::uint64_t kLookSalt = 0x6c6f6f6b2d657661ULL;   // "look-eva"
constexpr std::uint64_t kNoiseSalt = 0x6e6f6973652d6576ULL;  // "noise-ev"

}  // namespace

struct Perception::Impl {
  PerceptionConfig config;
  std::uint64_t look_seed, noise_seed;
  std::unique_ptr<vision::Detector> detector;
  vision::DetectionNoise noise;
  sim::ColorRenderer renderer;
  sim::ColorScene scene;
  // The simulated neighbours: scene.bodies[first_neighbour, + neighbours) with the colour camera.
  std::size_t first_neighbour = 0, neighbours = 0;
  // The fingers: scene.bodies[first_hand, end) once set_hand gave them.
  std::size_t first_hand = 0;
  bool hand = false;
  Rng look_rng{0}, noise_rng{0};
  cv::Mat frame;
  cv::Mat image;  // header of the last frame: `frame` or the caller's exact mask
  vision::DetectorResult detection;
  vision::AppliedNoise applied;

  Impl(const PerceptionConfig& c, std::uint64_t seed)
      : config(c),
        look_seed(stream(seed, kLookSalt)),
        noise_seed(stream(seed, kNoiseSalt)),
        noise(vision::scaled(c.noise, c.noise_scale)) {
    config.validate();
    vision_dnn::DetectorOptions options;
    options.default_hsv = sim::target_hsv_range(config.appearance);
    options.onnx = config.onnx;
    detector = vision_dnn::make_detector(config.detector, options);
  }
};

Perception::Perception(const PerceptionConfig& config, std::uint64_t seed)
    : impl_(std::make_unique<Impl>(config, seed)) {}
Perception::~Perception() = default;
Perception::Perception(Perception&&) noexcept = default;
Perception& Perception::operator=(Perception&&) noexcept = default;

void Perception::begin_episode(std::uint64_t index, const sim::TableConfig& table,
                               const sim::VisibleBody& target,
                               const std::vector<sim::VisibleBody>& scenery) {
  Impl& m = *impl_;
  m.look_rng = Rng::for_item(m.look_seed, index);
  m.noise_rng = Rng::for_item(m.noise_seed, index);
  m.detector->reset();
  m.noise.reset();
  m.scene = {};
  m.neighbours = 0;
  m.hand = false;
  if (m.config.camera == CameraKind::Rgb) {
    m.scene = sim::draw_appearance(m.config.appearance, table, target.base_T_body.translation(),
                                   target.bounding_radius(), m.look_rng);
    // The target's shape and pose as given; draw_appearance placed a sphere of its size.
    const sim::Material look = m.scene.bodies[0].material;
    m.scene.bodies[0] = target;
    m.scene.bodies[0].material = look;
    for (sim::VisibleBody b : scenery) {
      b.material = {.albedo = {0.35, 0.35, 0.36}, .specular = 0.1};
      m.scene.bodies.push_back(b);
    }
    m.scene.validate();
  }
}

void Perception::add_neighbours(const std::vector<sim::VisibleBody>& neighbours) {
  Impl& m = *impl_;
  if (m.hand) {
    throw ConfigError("Perception::add_neighbours: called after set_hand; expected the "
                      "neighbours first, once per episode");
  }
  m.first_neighbour = m.scene.bodies.size();
  m.neighbours = neighbours.size();
  if (m.config.camera != CameraKind::Rgb) return;
  for (sim::VisibleBody b : neighbours) {
    b.material = sim::draw_neighbour_material(m.config.appearance, m.look_rng);
    m.scene.bodies.push_back(b);
  }
  m.scene.validate();
}

void Perception::move_neighbours(const std::vector<Eigen::Isometry3d>& base_T_neighbours) {
  Impl& m = *impl_;
  if (base_T_neighbours.size() != m.neighbours) {
    throw ConfigError("Perception::move_neighbours: " + std::to_string(base_T_neighbours.size()) +
                      " poses: expected " + std::to_string(m.neighbours) +
                      ", one per neighbour given to add_neighbours");
  }
  if (m.config.camera != CameraKind::Rgb) return;
  for (std::size_t i = 0; i < m.neighbours; ++i) {
    m.scene.bodies[m.first_neighbour + i].base_T_body = base_T_neighbours[i];
  }
}

void Perception::set_hand(const std::vector<sim::VisibleBody>& hand) {
  Impl& m = *impl_;
  if (m.config.camera != CameraKind::Rgb) return;
  if (!m.hand) m.first_hand = m.scene.bodies.size();
  m.hand = true;
  m.scene.bodies.resize(m.first_hand);
  m.scene.bodies.insert(m.scene.bodies.end(), hand.begin(), hand.end());
  for (std::size_t i = m.first_hand; i < m.scene.bodies.size(); ++i) {
    m.scene.bodies[i].validate("Perception::set_hand");
  }
}

control::Observation Perception::observe(const sim::PinholeCamera& camera,
                                         const Eigen::Isometry3d& base_T_camera,
                                         const Eigen::Isometry3d& base_T_target,
                                         const cv::Mat& exact_mask) {
  Impl& m = *impl_;
  vision::CameraFrame f;
  f.exact_mask = exact_mask;
  if (m.config.camera == CameraKind::Rgb) {
    m.scene.bodies[0].base_T_body = base_T_target;
    m.renderer.render(camera, base_T_camera, m.scene, m.look_rng, m.frame);
    f.image = m.frame;
    m.image = m.frame;
  } else {
    m.image = exact_mask;
  }
  m.detection = m.detector->detect(f);
  const std::optional<vision::Circle> seen =
      m.noise.apply(m.detection.circle(), camera.image_size(), m.noise_rng, &m.applied);
  if (!seen) return control::Observation::none();
  return control::Observation::from_circle(*seen, camera.image_size());
}

const cv::Mat& Perception::last_image() const { return impl_->image; }
const vision::DetectorResult& Perception::last_detection() const { return impl_->detection; }
const vision::AppliedNoise& Perception::last_noise() const { return impl_->applied; }
const sim::ColorScene& Perception::scene() const { return impl_->scene; }
const PerceptionConfig& Perception::config() const { return impl_->config; }

}  // namespace seegrasp::eval
