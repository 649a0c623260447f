#include "seegrasp/train/checkpoint.hpp"

#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "exact_number.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/nn/safetensors.hpp"

namespace seegrasp::train {

namespace {
namespace st = nn::safetensors;
using detail::exact_number;

constexpr const char* kMarker = "seegrasp_checkpoint";

const std::string& key(const std::map<std::string, std::string>& meta, const std::string& file,
                       const std::string& name) {
  const auto it = meta.find(name);
  if (it == meta.end()) throw FormatError(file + ": checkpoint metadata " + name + " missing");
  return it->second;
}

double parse_double(const std::map<std::string, std::string>& meta, const std::string& file,
                    const std::string& name, bool finite) {
  const std::string& text = key(meta, file, name);
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || (finite && !std::isfinite(v))) {
    throw FormatError(file + ": checkpoint metadata " + name + " = \"" + text +
                      "\": expected a " + (finite ? "finite " : "") + "number");
  }
  return v;
}

std::int64_t parse_int(const std::map<std::string, std::string>& meta, const std::string& file,
                       const std::string& name, std::int64_t min) {
  const std::string& text = key(meta, file, name);
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || end != text.c_str() + text.size() || v < min) {
    throw FormatError(file + ": checkpoint metadata " + name + " = \"" + text +
                      "\": expected an integer >= " + std::to_string(min));
  }
  return v;
}
}  // namespace

void write_checkpoint(const std::filesystem::path& path, const nn::Parameters& weights,
                      const nn::Adam* adam, const TrainerState& s) {
  std::vector<st::TensorToWrite> tensors;
  for (const auto& t : weights.tensors()) {
    tensors.push_back({t.name, std::vector<std::uint64_t>(t.shape.begin(), t.shape.end()),
                       t.span(), st::DType::F32});
  }
  std::map<std::string, std::string> meta;
  if (adam != nullptr) {
    for (auto& t : adam->state_tensors()) tensors.push_back(std::move(t));
    meta = adam->state_metadata();
  } else {
    meta["optimizer"] = "sgd";
  }
  meta[kMarker] = "1";
  meta["trainer.step"] = std::to_string(s.step);
  meta["trainer.best_valid_loss"] = exact_number(s.best_valid_loss);
  meta["trainer.best_step"] = std::to_string(s.best_step);
  meta["trainer.last_valid_step"] = std::to_string(s.last_valid_step);
  meta["trainer.last_valid_loss"] = exact_number(s.last_valid_loss);
  meta["trainer.log_loss_sum"] = exact_number(s.log_loss_sum);
  meta["trainer.log_loss_count"] = std::to_string(s.log_loss_count);
  meta["trainer.elapsed_s"] = exact_number(s.elapsed_s);
  meta["trainer.run_hash"] = s.run_hash;
  st::write(path, tensors, meta);
}

namespace {

TrainerState state_from(const std::map<std::string, std::string>& meta, const std::string& file) {
  TrainerState s;
  s.step = parse_int(meta, file, "trainer.step", 0);
  s.best_valid_loss = parse_double(meta, file, "trainer.best_valid_loss", false);
  s.best_step = parse_int(meta, file, "trainer.best_step", -1);
  s.last_valid_step = parse_int(meta, file, "trainer.last_valid_step", -1);
  s.last_valid_loss = parse_double(meta, file, "trainer.last_valid_loss", false);
  s.log_loss_sum = parse_double(meta, file, "trainer.log_loss_sum", true);
  s.log_loss_count = parse_int(meta, file, "trainer.log_loss_count", 0);
  s.elapsed_s = parse_double(meta, file, "trainer.elapsed_s", true);
  s.run_hash = key(meta, file, "trainer.run_hash");
  return s;
}

void require_marker(const std::map<std::string, std::string>& meta, const std::string& file) {
  if (!is_checkpoint_metadata(meta)) {
    throw FormatError(file + ": not a seegrasp checkpoint (metadata " + kMarker + " missing)");
  }
}

}  // namespace

bool is_checkpoint_metadata(const std::map<std::string, std::string>& metadata) {
  const auto it = metadata.find(kMarker);
  return it != metadata.end() && it->second == "1";
}

CheckpointSummary read_checkpoint_summary(const std::filesystem::path& path) {
  const st::Reader reader = st::Reader::open(path);
  const std::string file = path.string();
  const auto& meta = reader.metadata();
  require_marker(meta, file);
  CheckpointSummary c;
  c.state = state_from(meta, file);
  c.optimizer = key(meta, file, "optimizer");
  c.learning_rate = c.optimizer == "adam" ? parse_double(meta, file, "learning_rate", false)
                                          : std::numeric_limits<double>::quiet_NaN();
  for (const st::TensorInfo& t : reader.header().tensors) {
    const bool moment = t.name.rfind("exp_avg", 0) == 0;
    (moment ? c.optimizer_tensors : c.weight_tensors) += 1;
    if (!moment) c.parameters += t.element_count();
  }
  return c;
}

TrainerState read_checkpoint(const std::filesystem::path& path, nn::Parameters& weights,
                             nn::Adam* adam) {
  const st::Reader reader = st::Reader::open(path);
  const std::string file = path.string();
  const auto& meta = reader.metadata();
  require_marker(meta, file);
  const std::string& optimizer = key(meta, file, "optimizer");
  const std::string expected = adam != nullptr ? "adam" : "sgd";
  if (optimizer != expected) {
    throw FormatError(file + ": checkpoint of a run with optimizer " + optimizer +
                      ", this run uses " + expected);
  }
  TrainerState s = state_from(meta, file);

  // Straight into the caller's weights (no second copy of a 400 MB network): a bad file leaves
  // them partly overwritten, and the trainer gives up on such a file anyway.
  for (auto& t : weights.tensors()) {
    const st::TensorInfo* info = reader.header().find(t.name);
    if (info == nullptr) throw FormatError(file + ": tensor " + t.name + " missing");
    const std::vector<std::uint64_t> shape(t.shape.begin(), t.shape.end());
    if (info->shape != shape) {
      throw FormatError(file + ": tensor " + t.name + " has another shape than the run's " +
                        t.shape_string());
    }
    reader.read_f32(*info, t.span());
    for (const float v : t.values) {
      if (!std::isfinite(v)) throw FormatError(file + ": tensor " + t.name + " is not finite");
    }
  }
  if (adam != nullptr) {
    adam->load_state(reader);
    if (adam->steps() != s.step) {
      throw FormatError(file + ": the optimiser has taken " + std::to_string(adam->steps()) +
                        " steps, the trainer " + std::to_string(s.step));
    }
  }
  return s;
}

}  // namespace seegrasp::train
