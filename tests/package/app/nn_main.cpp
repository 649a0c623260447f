// seegrasp::nn's headers use std::span: a program that builds models in memory or reads
// safetensors files itself is C++20 (the controller's headers alone need only C++17, main.cpp).
#include <cstdio>
#include <string>

#include "seegrasp/nn/model.hpp"
#include "seegrasp/nn/safetensors.hpp"

int main() {
  std::printf("dtype %s\n", std::string(seegrasp::nn::safetensors::dtype_name(
                                            seegrasp::nn::safetensors::DType::F32)).c_str());
  const seegrasp::nn::ModelSetup setup;
  std::printf("setup %s\n", setup.to_string().c_str());
  return 0;
}
