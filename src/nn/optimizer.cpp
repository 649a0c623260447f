#include "seegrasp/nn/optimizer.hpp"

#include <omp.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "kernel_table.hpp"
#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::nn {
namespace {

// Element-wise updates run in fixed chunks, so every element takes the same code path (vector
// body or scalar tail) whatever the thread count.
constexpr std::size_t kChunk = 1 << 14;

int team(int threads) { return threads > 0 ? threads : omp_get_max_threads(); }

template <typename F>
void for_chunks(std::size_t n, int threads, F&& f) {
  const std::size_t chunks = (n + kChunk - 1) / kChunk;
#pragma omp parallel for schedule(static) num_threads(team(threads))
  for (std::size_t c = 0; c < chunks; ++c) f(c * kChunk, std::min(n, (c + 1) * kChunk));
}

std::string number(double value) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

void require_layout(const Parameters& weights, const Gradients& gradients,
                    std::span<const Tensor> state, const char* who) {
  bool ok = weights.same_layout(gradients) && weights.tensor_count() == state.size();
  for (std::size_t i = 0; ok && i < state.size(); ++i) {
    ok = weights.tensors()[i].name == state[i].name && weights.tensors()[i].shape == state[i].shape;
  }
  if (!ok) {
    throw ConfigError(std::string(who) +
                      ".step: weights, gradients and optimiser state differ in layout");
  }
}

double metadata_number(const safetensors::Reader& reader, const std::string& key) {
  const auto it = reader.metadata().find(key);
  if (it == reader.metadata().end()) {
    throw FormatError(reader.path().string() + ": optimiser metadata key " + key + " missing");
  }
  try {
    std::size_t used = 0;
    const double value = std::stod(it->second, &used);
    if (used == it->second.size() && std::isfinite(value)) return value;
  } catch (const std::exception&) {
  }
  throw FormatError(reader.path().string() + ": optimiser metadata " + key + " = \"" + it->second +
                    "\": expected a finite number");
}

}  // namespace

void AdamConfig::validate() const {
  check::positive("adam", "learning_rate", learning_rate);
  if (!(std::isfinite(beta1) && beta1 >= 0 && beta1 < 1)) {
    check::fail("adam", "beta1", beta1, "a number in [0, 1)");
  }
  if (!(std::isfinite(beta2) && beta2 >= 0 && beta2 < 1)) {
    check::fail("adam", "beta2", beta2, "a number in [0, 1)");
  }
  check::positive("adam", "epsilon", epsilon);
}

Adam::Adam(const Parameters& like, const AdamConfig& config) : config_(config) {
  config_.validate();
  for (const auto& t : like.tensors()) {
    exp_avg_.push_back(Tensor{t.name, t.shape, FloatBuffer(t.size(), 0.0f)});
    exp_avg_sq_.push_back(Tensor{t.name, t.shape, FloatBuffer(t.size(), 0.0f)});
  }
}

void Adam::set_learning_rate(double learning_rate) {
  check::positive("adam", "learning_rate", learning_rate);
  config_.learning_rate = learning_rate;
}

void Adam::step(Parameters& weights, const Gradients& gradients, int threads) {
  require_layout(weights, gradients, exp_avg_, "adam");
  ++steps_;
  // torch.optim.Adam's single-tensor path: scalars in double, tensors in float32.
  const double bias1 = 1.0 - std::pow(config_.beta1, static_cast<double>(steps_));
  const double bias2 = 1.0 - std::pow(config_.beta2, static_cast<double>(steps_));
  detail::AdamStep s;
  s.step_size = static_cast<float>(config_.learning_rate / bias1);
  s.bias2_sqrt = static_cast<float>(std::sqrt(bias2));
  s.beta1 = static_cast<float>(config_.beta1);
  s.beta2 = static_cast<float>(config_.beta2);
  s.one_minus_beta1 = static_cast<float>(1.0 - config_.beta1);
  s.one_minus_beta2 = static_cast<float>(1.0 - config_.beta2);
  s.epsilon = static_cast<float>(config_.epsilon);
  // Operand order as in PyTorch's mul_/add_/addcmul_/addcdiv_ kernels (impl_elementwise.hpp);
  // every kernel copy gives the same bits.
  const detail::KernelTable& kernels = detail::active_kernels();
  for (std::size_t i = 0; i < exp_avg_.size(); ++i) {
    float* w = weights.tensors()[i].data();
    const float* g = gradients.tensors()[i].data();
    float* m = exp_avg_[i].data();
    float* v = exp_avg_sq_[i].data();
    for_chunks(exp_avg_[i].size(), threads, [&](std::size_t j0, std::size_t j1) {
      kernels.adam(s, j1 - j0, w + j0, g + j0, m + j0, v + j0);
    });
  }
}

std::vector<safetensors::TensorToWrite> Adam::state_tensors() const {
  std::vector<safetensors::TensorToWrite> out;
  for (const auto* set : {&exp_avg_, &exp_avg_sq_}) {
    const std::string prefix = set == &exp_avg_ ? "exp_avg." : "exp_avg_sq.";
    for (const auto& t : *set) {
      out.push_back({prefix + t.name, std::vector<std::uint64_t>(t.shape.begin(), t.shape.end()),
                     t.span(), safetensors::DType::F32});
    }
  }
  return out;
}

std::map<std::string, std::string> Adam::state_metadata() const {
  return {{"optimizer", "adam"},
          {"step", std::to_string(steps_)},
          {"learning_rate", number(config_.learning_rate)},
          {"beta1", number(config_.beta1)},
          {"beta2", number(config_.beta2)},
          {"epsilon", number(config_.epsilon)}};
}

void Adam::load_state(const safetensors::Reader& reader) {
  const std::string file = reader.path().string();
  const auto kind = reader.metadata().find("optimizer");
  if (kind == reader.metadata().end() || kind->second != "adam") {
    throw FormatError(file + ": optimiser metadata optimizer = \"" +
                      (kind == reader.metadata().end() ? std::string() : kind->second) +
                      "\": expected \"adam\"");
  }
  AdamConfig config;
  config.learning_rate = metadata_number(reader, "learning_rate");
  config.beta1 = metadata_number(reader, "beta1");
  config.beta2 = metadata_number(reader, "beta2");
  config.epsilon = metadata_number(reader, "epsilon");
  try {
    config.validate();
  } catch (const ConfigError& e) {
    throw FormatError(file + ": " + e.what());
  }
  const double step = metadata_number(reader, "step");
  if (step < 0 || step != std::floor(step) || step > 9.0e15) {
    throw FormatError(file + ": optimiser metadata step = " + number(step) +
                      ": expected a non-negative integer");
  }
  // Read everything into fresh tensors first so that a bad file leaves this object unchanged.
  std::vector<Tensor> first = exp_avg_, second = exp_avg_sq_;
  for (auto* set : {&first, &second}) {
    const std::string prefix = set == &first ? "exp_avg." : "exp_avg_sq.";
    for (auto& t : *set) {
      const std::string name = prefix + t.name;
      const auto* info = reader.header().find(name);
      if (info == nullptr) throw FormatError(file + ": tensor " + name + " missing");
      const std::vector<std::int64_t> shape(info->shape.begin(), info->shape.end());
      if (shape != t.shape) {
        throw FormatError(file + ": tensor " + name + " has shape " + shape_string(shape) +
                          ", expected " + t.shape_string());
      }
      reader.read_f32(*info, t.span());
      for (std::size_t j = 0; j < t.size(); ++j) {
        if (!std::isfinite(t.values[j])) {
          throw FormatError(file + ": tensor " + name + " has a non-finite value at element " +
                            std::to_string(j));
        }
      }
    }
  }
  exp_avg_ = std::move(first);
  exp_avg_sq_ = std::move(second);
  config_ = config;
  steps_ = static_cast<std::int64_t>(step);
}

void Adam::save(const std::filesystem::path& path) const {
  safetensors::write(path, state_tensors(), state_metadata());
}

void Adam::load(const std::filesystem::path& path) { load_state(safetensors::Reader::open(path)); }

Sgd::Sgd(double learning_rate) : learning_rate_(learning_rate) {
  check::positive("sgd", "learning_rate", learning_rate);
}

void Sgd::set_learning_rate(double learning_rate) {
  check::positive("sgd", "learning_rate", learning_rate);
  learning_rate_ = learning_rate;
}

void Sgd::step(Parameters& weights, const Gradients& gradients, int threads) {
  if (!weights.same_layout(gradients)) {
    throw ConfigError("sgd.step: weights and gradients differ in layout");
  }
  const float lr = static_cast<float>(learning_rate_);
  for (std::size_t i = 0; i < weights.tensor_count(); ++i) {
    float* w = weights.tensors()[i].data();
    const float* g = gradients.tensors()[i].data();
    for_chunks(weights.tensors()[i].size(), threads, [&](std::size_t j0, std::size_t j1) {
      for (std::size_t j = j0; j < j1; ++j) w[j] = w[j] - lr * g[j];
    });
  }
}

void StepLrSchedule::validate() const {
  check::positive("step_lr", "initial_lr", initial_lr);
  if (!(std::isfinite(gamma) && gamma > 0 && gamma <= 1)) {
    check::fail("step_lr", "gamma", gamma, "a factor in (0, 1]");
  }
  if (step_epochs < 1) check::fail("step_lr", "step_epochs", step_epochs, "an integer >= 1");
}

double StepLrSchedule::at_epoch(int epoch) const {
  validate();
  if (epoch < 0) check::fail("step_lr", "epoch", epoch, "an epoch >= 0");
  return initial_lr * std::pow(gamma, epoch / step_epochs);
}

}  // namespace seegrasp::nn
