// `seegrasp inspect RUN/checkpoint.safetensors`: where a training run stands (step, epoch,
// validation, optimiser) from the checkpoint's metadata, without reading its tensors.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "inspect.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/train/checkpoint.hpp"

namespace seegrasp::cli {
namespace {

// The run's steps per epoch from config.json beside the checkpoint, 0 if it is not there.
std::int64_t steps_per_epoch_beside(const std::filesystem::path& checkpoint) {
  const std::filesystem::path config = checkpoint.parent_path() / "config.json";
  std::error_code ec;
  if (!std::filesystem::is_regular_file(config, ec)) return 0;
  const auto j = nlohmann::json::parse(read_file(config, 16 << 20), nullptr, false);
  if (!j.is_object() || !j.contains("steps_per_epoch") || !j["steps_per_epoch"].is_number()) {
    return 0;
  }
  return j["steps_per_epoch"].get<std::int64_t>();
}

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nullptr; }

}  // namespace

void inspect_checkpoint(const InspectOptions& options) {
  const train::CheckpointSummary c = train::read_checkpoint_summary(options.file);
  const std::int64_t per_epoch = steps_per_epoch_beside(options.file);
  const train::TrainerState& s = c.state;
  nlohmann::json j = {{"file", options.file.string()},
                      {"kind", "checkpoint"},
                      {"step", s.step},
                      {"epoch", per_epoch > 0 ? nlohmann::json(double(s.step) / double(per_epoch))
                                              : nlohmann::json(nullptr)},
                      {"optimizer", c.optimizer},
                      {"learning_rate", number_or_null(c.learning_rate)},
                      {"best_valid_loss", number_or_null(s.best_valid_loss)},
                      {"best_step", s.best_step},
                      {"last_valid_loss", number_or_null(s.last_valid_loss)},
                      {"last_valid_step", s.last_valid_step},
                      {"elapsed_s", s.elapsed_s},
                      {"parameters", c.parameters},
                      {"weight_tensors", c.weight_tensors},
                      {"optimizer_tensors", c.optimizer_tensors},
                      {"run_hash", s.run_hash}};
  if (!options.json.empty() && write_inspect_json(options, j.dump(2) + "\n")) return;
  std::printf("%s: a training checkpoint (resume the run with seegrasp train --resume)\n",
              options.file.c_str());
  std::printf("  step         %lld", static_cast<long long>(s.step));
  if (per_epoch > 0) std::printf(" (epoch %.2f)", double(s.step) / double(per_epoch));
  std::printf(", %.0f s of training\n", s.elapsed_s);
  std::printf("  optimiser    %s", c.optimizer.c_str());
  if (std::isfinite(c.learning_rate)) std::printf(", learning rate %g", c.learning_rate);
  std::printf("\n  validation   best %.6g at step %lld, last %.6g at step %lld\n",
              s.best_valid_loss, static_cast<long long>(s.best_step), s.last_valid_loss,
              static_cast<long long>(s.last_valid_step));
  std::printf("  tensors      %zu of the model (%llu parameters), %zu of the optimiser\n",
              c.weight_tensors, static_cast<unsigned long long>(c.parameters),
              c.optimizer_tensors);
}

}  // namespace seegrasp::cli
