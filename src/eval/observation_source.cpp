#include "seegrasp/eval/observation_source.hpp"

#include "seegrasp/eval/eval_config.hpp"

namespace seegrasp::eval {

control::Observation ExactMaskSource::observe(const sim::World& world) {
  world.render_object_mask(mask_);
  return control::Observation::from_mask(mask_, vision::MaskEncoding::Coverage);
}

std::unique_ptr<ObservationSource> make_observation_source(const EvalConfig& config) {
  (void)config;
  return std::make_unique<ExactMaskSource>();
}

}  // namespace seegrasp::eval
