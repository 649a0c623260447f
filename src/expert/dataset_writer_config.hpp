#pragma once
// The dataset::WriterConfig of a generated dataset, in one place: the one-process generator and
// the merge of a sharded (MPI) run must write the same bytes, so they must agree on every field
// that reaches the file. Also the worker set-up both share. Private to seegrasp::expert.
#include <algorithm>
#include <optional>
#include <thread>
#include <vector>

#include "seegrasp/core/rng.hpp"
#include "seegrasp/dataset/writer.hpp"
#include "seegrasp/expert/dataset_generation.hpp"
#include "seegrasp/expert/demo_generator.hpp"
#include "seegrasp/expert/generator_config.hpp"
#include "seegrasp/sim/panda.hpp"

namespace seegrasp::expert::detail {

// Everything but the threading fields (compression_threads, max_pending_demos), which do not
// change the file's bytes.
inline dataset::WriterConfig dataset_writer_config(const GeneratorConfig& config,
                                                   const GenerationOptions& options,
                                                   const dataset::ImageFormat& image) {
  dataset::WriterConfig wc;
  wc.image = image;
  const auto lo = config.action_min(), hi = config.action_max();
  wc.action_min.assign(lo.begin(), lo.end());
  wc.action_max.assign(hi.begin(), hi.end());
  wc.yaw_rate_limit = config.turn_hand ? config.yaw_rate_limit : 0.0;
  wc.env_args = to_json(config, options.seed);
  wc.valid_fraction = options.valid_fraction;
  std::uint64_t split_state = options.seed ^ 0x5eed5911ca7e0000ULL;  // split seed from the seed
  wc.split_seed = splitmix64(split_state);
  wc.compression_level = options.compression_level;
  return wc;
}

// GenerationOptions::threads resolved: 0 = all cores.
inline int worker_threads(const GenerationOptions& options) {
  return options.threads > 0 ? options.threads
                             : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

// One generator per worker (each copies the robot into its own world), built before any file
// exists so that a bad configuration fails fast. The robot is options.robot or the Panda.
inline std::vector<DemoGenerator> make_generators(const GeneratorConfig& config,
                                                  const GenerationOptions& options, int threads) {
  std::optional<sim::RobotDescription> loaded;
  if (options.robot == nullptr) loaded.emplace(sim::panda::load());
  const sim::RobotDescription& robot = options.robot != nullptr ? *options.robot : *loaded;
  std::vector<DemoGenerator> generators;
  generators.reserve(static_cast<std::size_t>(threads));
  for (int t = 0; t < threads; ++t) generators.emplace_back(config, robot);
  return generators;
}

}  // namespace seegrasp::expert::detail
