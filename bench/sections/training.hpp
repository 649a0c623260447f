#pragma once
// The presets section's training figures (training.cpp): a step as the trainer runs it, in each
// precision the CPU supports, and with --profile every stage against the measured peak.
#include <nlohmann/json.hpp>
#include <string>

#include "../sections.hpp"
#include "seegrasp/nn/kernels.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/nn/profile.hpp"

namespace seegrasp::bench {

// Steps of zero gradients + forward/backward on `batch` random pairs sharing one target + one
// Adam update, repeated until `steps` of them ran without contention (measure.hpp) or four
// times as many ran; for each precision the CPU supports: {"fp32": {...}, "bf16": {...}}, each
// with step_ms_median, pairs_per_s, cpu_ms_per_pair, contention, and with options.profile the
// stage table ("profile").
nlohmann::json training_figures(const nn::Model& model, int threads, int batch, int steps,
                                const Options& options, const nn::PeakFlops& peak);

// A profile as JSON: per stage wall/CPU per thread, flops, GFLOP/s and share of `peak_gflops`
// (0: not compared), and whether a thread was held off its core during it.
nlohmann::json stages_json(const nn::SessionProfile& p, double peak_gflops);
// The same as a table on stderr, one row per stage this network has, then the whole call.
void print_stages(const nn::SessionProfile& p, const char* whole, double peak_gflops);

}  // namespace seegrasp::bench
