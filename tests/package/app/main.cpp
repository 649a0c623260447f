// Uses one public entry point of each linked module, so a missing symbol or header fails the build.
#include <cstdio>

#include "seegrasp/core/rng.hpp"
#ifdef SEEGRASP_CONSUMER_NN
#include "seegrasp/nn/safetensors.hpp"
#endif
#ifdef SEEGRASP_CONSUMER_CONTROL
#include "seegrasp/control/controller.hpp"
#endif

int main() {
  seegrasp::Rng rng(1);
  std::printf("rng %llu\n", static_cast<unsigned long long>(rng.next_u64() % 1000));
#ifdef SEEGRASP_CONSUMER_NN
  std::printf("dtype %s\n", std::string(seegrasp::nn::safetensors::dtype_name(
                                            seegrasp::nn::safetensors::DType::F32)).c_str());
#endif
#ifdef SEEGRASP_CONSUMER_CONTROL
  const seegrasp::control::ControllerConfig config{.object_width = 0.07};
  config.validate();
  std::printf("control max_speed %g\n", config.max_speed);
#endif
  return 0;
}
