#include "seegrasp/eval/observation_source.hpp"

#include "seegrasp/eval/camera_source.hpp"
#include "seegrasp/eval/eval_config.hpp"

namespace seegrasp::eval {

control::Observation ExactMaskSource::observe(const sim::World& world) {
  world.render_object_mask(mask_);
  return control::Observation::from_mask(mask_, vision::MaskEncoding::Coverage);
}

std::unique_ptr<ObservationSource> make_observation_source(const EvalConfig& config) {
  const PerceptionConfig& p = config.perception;
  if (p.camera == CameraKind::Exact && p.detector.kind == vision::DetectorSpec::Kind::Exact &&
      !vision::scaled(p.noise, p.noise_scale).any()) {
    return std::make_unique<ExactMaskSource>();
  }
  return std::make_unique<CameraSource>(p, config.seed);
}

}  // namespace seegrasp::eval
