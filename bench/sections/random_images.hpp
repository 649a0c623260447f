#pragma once
// Random 8-bit images of a network's input format (seeded per image), for the presets section.
#include <cstdint>
#include <vector>

#include "seegrasp/core/rng.hpp"
#include "seegrasp/nn/architecture.hpp"
#include "seegrasp/nn/image.hpp"

namespace seegrasp::bench {

struct RandomImages {
  std::vector<std::vector<std::uint8_t>> data;
  std::vector<nn::ImageView> views;
  RandomImages(int count, const nn::Architecture& a, std::uint64_t seed) {
    const int side = a.input_size, channels = a.input_channels();
    for (int i = 0; i < count; ++i) {
      Rng rng = Rng::for_item(seed, i);
      std::vector<std::uint8_t> image(std::size_t(side) * side * channels);
      for (auto& v : image) v = static_cast<std::uint8_t>(rng.below(256));
      data.push_back(std::move(image));
    }
    for (auto& d : data) views.push_back({d.data(), side, side, channels});
  }
};

}  // namespace seegrasp::bench
