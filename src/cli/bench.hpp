#pragma once
// `seegrasp bench`: each module adds a top-level section of the JSON report by registering a
// function, in its own file listed under the module in src/cli/CMakeLists.txt:
//
//   static nlohmann::json bench_sim(const seegrasp::cli::BenchOptions& options) { ... }
//   SEEGRASP_BENCH_SECTION("sim", bench_sim)
//
// The network's section is "presets" (bench.cpp). Sections run in registration order.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

namespace seegrasp::cli {

struct BenchOptions {
  std::string preset = "all";  // network presets to time: paper, paper_128, quick or all
  int threads = 0;             // OpenMP threads; 0 = all cores
  bool quick = false;          // fewer repetitions (a smoke test, not for quoting)
  bool profile = false;        // also time every stage of a tick and of a training step
  std::filesystem::path model, dataset;  // a trained model and its dataset (precision section)
  std::filesystem::path json;  // also write the report here
  std::vector<std::string> sections;  // report sections to run ("presets", "sim", ...); empty = all
};

using BenchSection = nlohmann::json (*)(const BenchOptions&);

std::vector<std::pair<std::string, BenchSection>>& bench_sections();

// Measuring helpers shared by the sections (bench.cpp).
double percentile(std::vector<double> values, double q);  // q in [0, 1], linear interpolation
double process_cpu_s();  // CPU seconds of the whole process so far (all threads)
double thread_cpu_s();   // CPU seconds of the calling thread so far
double peak_rss_mb();    // peak resident memory of this process, MiB
double load_average();   // the 1-minute load average when the section ran

struct BenchSectionRegistration {
  BenchSectionRegistration(const char* name, BenchSection section) {
    bench_sections().emplace_back(name, section);
  }
};

}  // namespace seegrasp::cli

#define SEEGRASP_BENCH_CONCAT2(a, b) a##b
#define SEEGRASP_BENCH_CONCAT(a, b) SEEGRASP_BENCH_CONCAT2(a, b)
#define SEEGRASP_BENCH_SECTION(name, section)                                   \
  static const ::seegrasp::cli::BenchSectionRegistration SEEGRASP_BENCH_CONCAT( \
      bench_registration_, __LINE__)(name, section);
