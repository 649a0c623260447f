// Uses one public entry point of each linked module, so a missing symbol or header fails the build.
#include <cstdio>

#include "seegrasp/core/rng.hpp"
#ifdef SEEGRASP_CONSUMER_NN
#include "seegrasp/nn/safetensors.hpp"
#endif

int main() {
  seegrasp::Rng rng(1);
  std::printf("rng %llu\n", static_cast<unsigned long long>(rng.next_u64() % 1000));
#ifdef SEEGRASP_CONSUMER_NN
  std::printf("dtype %s\n", std::string(seegrasp::nn::safetensors::dtype_name(
                                            seegrasp::nn::safetensors::DType::F32)).c_str());
#endif
  return 0;
}
