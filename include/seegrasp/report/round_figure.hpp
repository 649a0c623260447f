#pragma once
// The curve of an iterative training run (DAgger, docs/dagger.md): the held-out success rate of
// each scenario against the round, round 0 being the starting policy, as a PNG with the CSV of
// its series beside it. Written atomically per file; throws FileError naming the path.
#include <filesystem>
#include <string>
#include <vector>

namespace seegrasp::report {

struct RoundSeries {
  std::string label;              // the scenario, e.g. "dynamic:0.05"
  std::vector<double> success{};  // success rate after each round (index = round), in [0, 1]
};

// success_vs_round.{png,csv} (the PNG's name is `png`, the CSV beside it). `rounds` are the
// rounds the series' entries belong to (0, 1, ...); every series has one entry per round.
// Throws ConfigError if a series' length differs from rounds'. Returns the files written.
std::vector<std::filesystem::path> write_round_figure(const std::vector<int>& rounds,
                                                      const std::vector<RoundSeries>& series,
                                                      const std::filesystem::path& png);

}  // namespace seegrasp::report
