#include "seegrasp/eval/observation_source.hpp"

namespace seegrasp::eval {

control::Observation ExactMaskSource::observe(const sim::World& world) {
  world.render_object_mask(mask_);
  return control::Observation::from_mask(mask_, vision::MaskEncoding::Coverage);
}

}  // namespace seegrasp::eval
