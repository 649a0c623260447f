// `seegrasp bench --sections precision --model M --dataset D`: what the narrower head copies
// (bf16, int8) cost in accuracy on a trained model, measured on the dataset's held-out images:
// the largest and mean output difference from the float32 head, raw and in physical units.
#include <algorithm>
#include <array>
#include <cmath>
#include <iostream>
#include <vector>

#include "../sections.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/dataset/reader.hpp"
#include "seegrasp/nn/inference_session.hpp"
#include "seegrasp/nn/model.hpp"

namespace seegrasp::bench {

nlohmann::json precision_section(const Options& options) {
  if (options.model.empty() || options.dataset.empty()) {
    return {{"skipped", "needs --model and --dataset (a trained model and its dataset)"}};
  }
  const nn::Model model = nn::load_model(options.model);
  const dataset::Reader reader(options.dataset);
  const dataset::ImageFormat format = reader.image_format();
  if (format.height != model.architecture.input_size ||
      format.channels != model.architecture.input_channels()) {
    throw ConfigError("bench: " + options.dataset.string() + " holds " +
                      std::to_string(format.width) + "x" + std::to_string(format.height) + "x" +
                      std::to_string(format.channels) + " images; " + options.model.string() +
                      " takes " + std::to_string(model.architecture.input_size) + " px with " +
                      std::to_string(model.architecture.input_channels()) + " channels");
  }
  // The held-out demonstrations (mask/valid), or all of them in a file without that split.
  const auto names = reader.split_names();
  const bool held_out = std::find(names.begin(), names.end(), "valid") != names.end();
  const std::string split = held_out ? "valid" : "all";
  std::vector<std::uint32_t> demos;
  if (held_out) {
    demos = reader.split("valid");
  } else {
    for (const auto& d : reader.demos()) demos.push_back(d.demo);
  }
  const int wanted = options.quick ? 100 : 1000;
  const int threads = options.threads;

  nn::InferenceSession exact(model, {.threads = threads});
  std::vector<std::pair<nn::HeadPrecision, nn::InferenceSession>> narrow;
  for (const auto p : {nn::HeadPrecision::Bf16, nn::HeadPrecision::Int8}) {
    narrow.emplace_back(p, nn::InferenceSession(model, {.threads = threads, .head_precision = p}));
  }
  // Per precision: largest and summed |difference| per output, raw.
  std::vector<std::array<double, 4>> worst(narrow.size(), {0, 0, 0, 0}),
      sum(narrow.size(), {0, 0, 0, 0});
  std::array<double, 4> scale{0, 0, 0, 0};  // largest |raw output| of the float32 head
  std::vector<std::uint8_t> target(format.bytes()), current(format.bytes());
  const auto view = [&](const std::vector<std::uint8_t>& image) {
    return nn::ImageView{image.data(), format.height, format.width, format.channels};
  };
  int samples = 0;
  for (std::uint32_t demo : demos) {
    if (samples >= wanted) break;
    reader.read_target_image(demo, target);
    exact.set_target(view(target));
    for (auto& [p, session] : narrow) session.set_target(view(target));
    const std::uint64_t n = reader.demo(demo).num_samples;
    // A few samples spread over each demonstration, far and near.
    for (std::uint64_t i = 0; i < n && samples < wanted; i += std::max<std::uint64_t>(1, n / 8)) {
      const dataset::SampleRef ref{demo, static_cast<std::uint32_t>(i)};
      reader.read_samples({&ref, 1}, current, {});
      const nn::RawOutput y = exact.predict(view(current));
      for (int k = 0; k < 4; ++k) scale[k] = std::max(scale[k], double(std::abs(y[k])));
      for (std::size_t j = 0; j < narrow.size(); ++j) {
        const nn::RawOutput z = narrow[j].second.predict(view(current));
        for (int k = 0; k < 4; ++k) {
          const double d = std::abs(double(z[k]) - double(y[k]));
          worst[j][k] = std::max(worst[j][k], d);
          sum[j][k] += d;
        }
      }
      ++samples;
    }
  }
  if (samples == 0) {
    throw ConfigError("bench: " + options.dataset.string() + " has no samples");
  }
  nlohmann::json out;
  out["model"] = options.model.string();
  out["dataset"] = options.dataset.string();
  out["split"] = split;
  out["samples"] = samples;
  out["f32_max_abs_raw_output"] = scale;
  // Raw outputs are normalised labels; a raw difference d is d * (max - min) in physical units.
  std::array<double, 4> range{};
  for (int k = 0; k < 4; ++k) range[k] = reader.action_max()[k] - reader.action_min()[k];
  std::cerr << "precision: " << samples << " held-out samples of " << options.dataset.string()
            << "; raw outputs of the float32 head up to " << scale[0] << ", " << scale[1] << ", "
            << scale[2] << ", " << scale[3] << "\n";
  for (std::size_t j = 0; j < narrow.size(); ++j) {
    const std::string name(nn::head_precision_name(narrow[j].first));
    std::array<double, 4> mean{}, physical{};
    double largest = 0;
    for (int k = 0; k < 4; ++k) {
      mean[k] = sum[j][k] / samples;
      physical[k] = worst[j][k] * range[k];
      largest = std::max(largest, worst[j][k]);
    }
    out[name] = {{"max_abs_raw_difference", worst[j]},
                 {"mean_abs_raw_difference", mean},
                 {"max_abs_difference_physical", physical},
                 {"max_abs_raw_difference_all", largest}};
    std::cerr << "  " << name << ": max |raw difference| " << largest << " (vx " << worst[j][0]
              << ", vy " << worst[j][1] << ", vz " << worst[j][2] << ", width " << worst[j][3]
              << "); in m/s and m: " << physical[0] << ", " << physical[1] << ", " << physical[2]
              << ", " << physical[3] << "\n";
  }
  return out;
}

}  // namespace seegrasp::bench
