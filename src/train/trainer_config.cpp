#include "seegrasp/train/trainer_config.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/untrusted_text.hpp"

namespace seegrasp::train {

namespace {
constexpr std::string_view kWhere = "trainer";
using Json = nlohmann::ordered_json;

// Doubles go through JSON as numbers; nlohmann prints them with enough digits to round-trip.
Json result_json(const TrainerConfig& c) {
  Json j;
  j["preset"] = c.preset;
  j["init"] = c.init.empty() ? Json(nullptr) : Json(c.init.filename().string());
  j["optimizer"] = std::string(optimizer_name(c.optimizer));
  j["learning_rate"] = c.learning_rate;
  j["lr_step_epochs"] = c.lr_step_epochs;
  j["lr_gamma"] = c.lr_gamma;
  j["batch_size"] = c.batch_size;
  j["dropout"] = c.dropout;
  j["shuffle"] = c.shuffle;
  j["seed"] = c.seed;
  j["precision"] = std::string(nn::training_precision_name(c.precision));
  // Which steps are validated decides which weights become model.safetensors.
  j["validate_every_steps"] = c.validate_every_steps;
  return j;
}

template <typename T>
T field(const Json& j, const char* key, std::string_view source) {
  const auto it = j.find(key);
  if (it == j.end()) {
    throw FormatError(std::string(source) + ": field " + key + " missing");
  }
  try {
    return it->get<T>();
  } catch (const nlohmann::json::exception&) {
    throw FormatError(std::string(source) + ": field " + key + " = " + it->dump() +
                      " has the wrong type");
  }
}

std::string show(const Json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }
}  // namespace

std::string_view optimizer_name(OptimizerKind kind) {
  return kind == OptimizerKind::Sgd ? "sgd" : "adam";
}

OptimizerKind parse_optimizer(std::string_view name, std::string_view where) {
  if (name == "adam") return OptimizerKind::Adam;
  if (name == "sgd") return OptimizerKind::Sgd;
  throw ConfigError(std::string(where) + " = \"" + std::string(name) +
                    "\": expected \"adam\" or \"sgd\"");
}

TrainerConfig TrainerConfig::for_preset(std::string_view preset) {
  TrainerConfig c;
  if (preset == "paper") {
    // Paper §4.4: Adam, lr 1e-4 halved at regular intervals, batch 256. The interval and the
    // length are not given; 10 and 30 epochs are our choice.
    c.preset = "paper";
    return c;
  }
  if (preset == "quick") {
    // Tuned on `seegrasp generate --preset quick` data on 2 cores (docs/training.md has the
    // curve): small batches give many more steps in the few minutes the demo allows, and the
    // small network tolerates a larger rate than the paper's.
    c.preset = "quick";
    c.learning_rate = 1e-3;
    c.batch_size = 64;
    c.epochs = 8;
    c.lr_step_epochs = 3;
    c.lr_gamma = 0.5;
    c.checkpoint_every_steps = 200;
    c.log_every_steps = 25;
    return c;
  }
  throw ConfigError("trainer.preset = \"" + std::string(preset) +
                    "\": expected \"paper\" or \"quick\"");
}

void TrainerConfig::validate() const {
  if (dataset.empty()) check::fail(kWhere, "dataset", "\"\"", "the path of a dataset file");
  if (run_dir.empty()) check::fail(kWhere, "run_dir", "\"\"", "the path of the run folder");
  if (init.empty() && preset != "paper" && preset != "quick") {
    check::fail(kWhere, "preset", "\"" + preset + "\"", "\"paper\" or \"quick\"");
  }
  if (optimizer != OptimizerKind::Adam && optimizer != OptimizerKind::Sgd) {
    check::fail(kWhere, "optimizer", static_cast<int>(optimizer), "adam or sgd");
  }
  if (!(std::isfinite(learning_rate) && learning_rate > 0 && learning_rate <= 1e30)) {
    check::fail(kWhere, "learning_rate", learning_rate, "a finite rate > 0");
  }
  if (lr_step_epochs < 1) check::fail(kWhere, "lr_step_epochs", lr_step_epochs, "epochs >= 1");
  if (!(std::isfinite(lr_gamma) && lr_gamma > 0 && lr_gamma <= 1)) {
    check::fail(kWhere, "lr_gamma", lr_gamma, "a factor in (0, 1]");
  }
  if (batch_size < 1 || batch_size > 65536) {
    check::fail(kWhere, "batch_size", batch_size, "pairs in [1, 65536]");
  }
  if (!(std::isfinite(dropout) && dropout < 1.0)) {
    check::fail(kWhere, "dropout", dropout, "a probability in [0, 1), or < 0 for the model's");
  }
  if (steps < 0) check::fail(kWhere, "steps", steps, "steps >= 0 (0: use epochs)");
  if (steps == 0 && (epochs < 1 || epochs > 1000000)) {
    check::fail(kWhere, "epochs", epochs, "epochs in [1, 1000000] when steps = 0");
  }
  check::in_range(kWhere, "threads", threads, 0, 256);
  if (checkpoint_every_steps < 0) {
    check::fail(kWhere, "checkpoint_every_steps", checkpoint_every_steps, "steps >= 0");
  }
  if (validate_every_steps < 0) {
    check::fail(kWhere, "validate_every_steps", validate_every_steps, "steps >= 0");
  }
  if (log_every_steps < 1) check::fail(kWhere, "log_every_steps", log_every_steps, "steps >= 1");
  if (prefetch_batches < 1 || prefetch_batches > 64) {
    check::fail(kWhere, "prefetch_batches", prefetch_batches, "batches in [1, 64]");
  }
  if (stop_after_steps < 0) check::fail(kWhere, "stop_after_steps", stop_after_steps, ">= 0");
  if (!nn::training_precision_supported(precision)) {
    check::fail(kWhere, "precision", std::string(nn::training_precision_name(precision)),
                "fp32 on this CPU (bf16 needs AVX-512 BF16)");
  }
}

std::string config_to_json(const TrainerConfig& c) {
  Json j;
  j["dataset"] = c.dataset.string();
  j["run_dir"] = c.run_dir.string();
  j["preset"] = c.preset;
  j["init"] = c.init.string();
  j["optimizer"] = std::string(optimizer_name(c.optimizer));
  j["learning_rate"] = c.learning_rate;
  j["lr_step_epochs"] = c.lr_step_epochs;
  j["lr_gamma"] = c.lr_gamma;
  j["batch_size"] = c.batch_size;
  j["dropout"] = c.dropout;
  j["shuffle"] = c.shuffle;
  j["seed"] = c.seed;
  j["precision"] = std::string(nn::training_precision_name(c.precision));
  j["epochs"] = c.epochs;
  j["steps"] = c.steps;
  j["threads"] = c.threads;
  j["checkpoint_every_steps"] = c.checkpoint_every_steps;
  j["validate_every_steps"] = c.validate_every_steps;
  j["log_every_steps"] = c.log_every_steps;
  j["prefetch_batches"] = c.prefetch_batches;
  return j.dump(2);
}

TrainerConfig config_from_json(std::string_view text, std::string_view source) {
  check_json_nesting(text, source);
  const Json j = Json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object()) throw FormatError(std::string(source) + ": not a JSON object");
  TrainerConfig c;
  c.dataset = field<std::string>(j, "dataset", source);
  c.run_dir = field<std::string>(j, "run_dir", source);
  c.preset = field<std::string>(j, "preset", source);
  c.init = field<std::string>(j, "init", source);
  try {
    c.optimizer = parse_optimizer(field<std::string>(j, "optimizer", source), "optimizer");
  } catch (const ConfigError& e) {
    throw FormatError(std::string(source) + ": " + e.what());
  }
  c.learning_rate = field<double>(j, "learning_rate", source);
  c.lr_step_epochs = field<int>(j, "lr_step_epochs", source);
  c.lr_gamma = field<double>(j, "lr_gamma", source);
  c.batch_size = field<int>(j, "batch_size", source);
  c.dropout = field<double>(j, "dropout", source);
  c.shuffle = field<bool>(j, "shuffle", source);
  c.seed = field<std::uint64_t>(j, "seed", source);
  // Run folders from before the precision option trained in float32.
  const std::string precision =
      j.contains("precision") ? field<std::string>(j, "precision", source) : std::string("fp32");
  try {
    c.precision = nn::parse_training_precision(precision, "precision");
  } catch (const ConfigError& e) {
    throw FormatError(std::string(source) + ": " + e.what());
  }
  c.epochs = field<int>(j, "epochs", source);
  c.steps = field<std::int64_t>(j, "steps", source);
  c.threads = field<int>(j, "threads", source);
  c.checkpoint_every_steps = field<std::int64_t>(j, "checkpoint_every_steps", source);
  c.validate_every_steps = field<std::int64_t>(j, "validate_every_steps", source);
  c.log_every_steps = field<std::int64_t>(j, "log_every_steps", source);
  c.prefetch_batches = field<int>(j, "prefetch_batches", source);
  return c;
}

std::string result_fields_json(const TrainerConfig& config) { return result_json(config).dump(); }

std::vector<std::string> result_differences(const TrainerConfig& saved, const TrainerConfig& now) {
  const Json a = result_json(saved), b = result_json(now);
  std::vector<std::string> out;
  for (auto it = a.begin(); it != a.end(); ++it) {
    // Without an init file the preset decides the network; with one it only chose the recipe.
    if (it.key() == "init") continue;
    if (it.key() == "preset" && !saved.init.empty() && !now.init.empty()) continue;
    const Json& other = b.at(it.key());
    if (*it != other) {
      out.push_back(it.key() + ": " + show(*it) + " in the run folder, " + show(other) + " now");
    }
  }
  if (saved.init.empty() != now.init.empty()) {
    out.push_back(std::string("init: ") +
                  (saved.init.empty() ? "none" : saved.init.string()) + " in the run folder, " +
                  (now.init.empty() ? "none" : now.init.string()) + " now");
  }
  return out;
}

}  // namespace seegrasp::train
