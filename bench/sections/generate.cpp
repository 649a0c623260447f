// The "generate" section: expert demonstrations written to a scratch dataset, as `seegrasp
// generate` does (target: >= 1000 pairs/s at 224x224 RGB on 2 cores).
#include <unistd.h>

#include <filesystem>

#include "../measure.hpp"
#include "../sections.hpp"
#include "seegrasp/core/resource_usage.hpp"
#include "seegrasp/expert/dataset_generation.hpp"

namespace seegrasp::bench {

namespace {

nlohmann::json bench_one(int size, int channels, std::uint64_t pairs, int threads) {
  expert::GeneratorConfig config;
  config.image.size = size;
  config.image.channels = channels;
  config.world.camera.resolution = size;
  expert::GenerationOptions options;
  options.pairs = pairs;
  options.threads = threads;
  const auto path = std::filesystem::temp_directory_path() /
                    ("seegrasp-bench-" + std::to_string(::getpid()) + "-generate.h5");
  const double cpu0 = process_cpu_s();
  const expert::GenerationStats stats = expert::generate_dataset(path, config, options);
  const double cpu = process_cpu_s() - cpu0;
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  std::filesystem::remove(path, ec);
  nlohmann::json out;
  out["image"] = std::to_string(size) + "x" + std::to_string(size) + "x" + std::to_string(channels);
  out["pairs"] = stats.pairs;
  out["demos"] = stats.demos;
  out["threads"] = stats.threads;
  out["seconds"] = stats.seconds;
  out["pairs_per_s"] = stats.pairs_per_s;
  out["cpu_ms_per_pair"] = cpu * 1e3 / double(stats.pairs);
  out["bytes_per_pair"] = double(bytes) / double(stats.pairs);
  return out;
}

}  // namespace

nlohmann::json generate_section(const Options& options) {
  const std::uint64_t pairs = options.quick ? 1000 : 10000;
  nlohmann::json out;
  out["paper"] = bench_one(224, 3, pairs, options.threads);
  out["quick"] = bench_one(96, 1, pairs, options.threads);
  out["peak_rss_mb"] = peak_rss_mib();
  out["load_average_1min"] = load_average();
  return out;
}

}  // namespace seegrasp::bench
