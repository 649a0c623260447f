#include "seegrasp/nn/training_precision.hpp"

#include <string>

#include "seegrasp/core/error.hpp"
#include "seegrasp/nn/kernels.hpp"

namespace seegrasp::nn {

std::string_view training_precision_name(TrainingPrecision precision) {
  return precision == TrainingPrecision::Bf16 ? "bf16" : "fp32";
}

TrainingPrecision parse_training_precision(std::string_view name, std::string_view what) {
  for (const TrainingPrecision p : {TrainingPrecision::F32, TrainingPrecision::Bf16}) {
    if (name == training_precision_name(p)) return p;
  }
  throw ConfigError(std::string(what) + " = \"" + std::string(name) +
                    "\": expected fp32 or bf16");
}

bool training_precision_supported(TrainingPrecision precision) {
  return precision == TrainingPrecision::F32 || bf16_products_available();
}

TrainingPrecision fastest_training_precision() {
  try {
    return bf16_products_available() ? TrainingPrecision::Bf16 : TrainingPrecision::F32;
  } catch (const ConfigError&) {
    // A bad SEEGRASP_KERNELS: the first kernel call reports it; fp32 runs on every copy.
    return TrainingPrecision::F32;
  }
}

}  // namespace seegrasp::nn
