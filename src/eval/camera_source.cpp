#include "seegrasp/eval/camera_source.hpp"

#include "seegrasp/core/error.hpp"
#include "seegrasp/eval/eval_config.hpp"
#include "seegrasp/sim/hand_view.hpp"

namespace seegrasp::eval {

CameraSource::CameraSource(const PerceptionConfig& config, std::uint64_t seed)
    : perception_(config, seed) {}

void CameraSource::begin_episode(std::uint64_t index) {
  index_ = index;
  new_episode_ = true;
}

control::Observation CameraSource::observe(const sim::World& world) {
  const Eigen::Isometry3d base_T_object = world.base_T_object();
  if (new_episode_) {
    const sim::SceneConfig& scene = world.scene();
    std::vector<sim::VisibleBody> scenery;
    if (scene.support.kind == sim::SupportConfig::Kind::Pedestal) {
      // The column from the table up to the object's underside.
      const Eigen::Vector3d p = base_T_object.translation();
      const double bottom = p.z() - scene.object.support(base_T_object.linear().transpose() *
                                                         -Eigen::Vector3d::UnitZ());
      if (bottom > 1e-3) {
        sim::VisibleBody column;
        column.shape = sim::VisibleBody::Shape::Cylinder;
        column.half_extents = {scene.support.pedestal_radius, scene.support.pedestal_radius,
                               bottom / 2};
        column.base_T_body.translation() = Eigen::Vector3d(p.x(), p.y(), bottom / 2);
        scenery.push_back(column);
      }
    }
    perception_.begin_episode(index_, scene.table, sim::visible_body(scene.object, base_T_object),
                              scenery);
    std::vector<sim::VisibleBody> neighbours;
    for (const sim::Neighbour& n : scene.neighbours) {
      neighbours.push_back(sim::visible_body(n.shape, n.base_T_neighbour));
    }
    perception_.add_neighbours(neighbours);
    new_episode_ = false;
  }
  if (!world.scene().neighbours.empty()) perception_.move_neighbours(world.base_T_neighbours());
  if (world.config().hand_in_view) perception_.set_hand(world.visible_hand());
  world.render_object_mask(mask_);
  return perception_.observe(world.camera(), world.base_T_camera(), base_T_object, mask_);
}

const cv::Mat& CameraSource::last_image() const { return perception_.last_image(); }

std::unique_ptr<ObservationSource> make_observation_source(const EvalConfig& config) {
  const PerceptionConfig& p = config.perception;
  if (p.camera == CameraKind::Exact && p.detector.kind == vision::DetectorSpec::Kind::Exact &&
      !vision::scaled(p.noise, p.noise_scale).any()) {
    return std::make_unique<ExactMaskSource>();
  }
  return std::make_unique<CameraSource>(p, config.seed);
}

}  // namespace seegrasp::eval
