#pragma once
// Optimisers and the learning-rate schedule (paper §4.4: Adam, lr 1e-4 halved at regular
// intervals, batch 256).
//
// Adam follows torch.optim.Adam (amsgrad off, no weight decay) step for step, in float32:
//   t += 1
//   m = beta1 * m + (1 - beta1) * g
//   v = beta2 * v + (1 - beta2) * g * g
//   w -= (lr / (1 - beta1^t)) * m / (sqrt(v) / sqrt(1 - beta2^t) + eps)
// SGD is plain w -= lr * g (no momentum, no weight decay).
//
// State is owned per parameter tensor (index-aligned with Parameters::tensors(), named after it),
// never keyed by address. It serialises to safetensors ("exp_avg.<name>", "exp_avg_sq.<name>",
// F32, plus metadata), so a resumed run continues bit-identically. Steps are element-wise and cut
// into fixed chunks: the result does not depend on the thread count.
#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "seegrasp/nn/parameters.hpp"
#include "seegrasp/nn/safetensors.hpp"

namespace seegrasp::nn {

struct AdamConfig {
  double learning_rate = 1e-4;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double epsilon = 1e-8;
  // Throws ConfigError: learning_rate > 0, betas in [0, 1), epsilon > 0 (all finite).
  void validate() const;
  bool operator==(const AdamConfig&) const = default;
};

class Adam {
 public:
  // Moments zero, step count 0, laid out like `like`. Throws ConfigError (config).
  Adam(const Parameters& like, const AdamConfig& config = {});

  // One update of `weights` with `gradients` at the current learning rate. threads 0 = all.
  // Throws ConfigError if the layouts differ from the state's.
  void step(Parameters& weights, const Gradients& gradients, int threads = 0);

  double learning_rate() const { return config_.learning_rate; }
  // For schedules (StepLrSchedule). Throws ConfigError unless finite and > 0.
  void set_learning_rate(double learning_rate);
  const AdamConfig& config() const { return config_; }
  std::int64_t steps() const { return steps_; }
  std::span<const Tensor> first_moments() const { return exp_avg_; }
  std::span<const Tensor> second_moments() const { return exp_avg_sq_; }

  // The state as safetensors tensors (views of this object's memory, valid while it lives and is
  // not stepped) and metadata ("optimizer" = "adam", "step", "learning_rate", "beta1", "beta2",
  // "epsilon", doubles printed with 17 significant digits). For embedding in a checkpoint file.
  std::vector<safetensors::TensorToWrite> state_tensors() const;
  std::map<std::string, std::string> state_metadata() const;
  // Restores the state from a file holding state_tensors() and state_metadata() (other tensors
  // and keys are ignored). Throws FormatError naming the file and the tensor or key (missing,
  // wrong shape, not "adam", non-finite values).
  void load_state(const safetensors::Reader& reader);

  // state_tensors() + state_metadata() written atomically / read back. Throws FileError,
  // FormatError.
  void save(const std::filesystem::path& path) const;
  void load(const std::filesystem::path& path);

 private:
  AdamConfig config_;
  std::int64_t steps_ = 0;
  std::vector<Tensor> exp_avg_;
  std::vector<Tensor> exp_avg_sq_;
};

class Sgd {
 public:
  // Throws ConfigError unless learning_rate is finite and > 0.
  explicit Sgd(double learning_rate);
  // weights -= lr * gradients. Throws ConfigError if the layouts differ.
  void step(Parameters& weights, const Gradients& gradients, int threads = 0);
  double learning_rate() const { return learning_rate_; }
  void set_learning_rate(double learning_rate);

 private:
  double learning_rate_;
};

// lr(epoch) = initial_lr * gamma ^ floor(epoch / step_epochs), as torch.optim.lr_scheduler.StepLR
// stepped once per epoch. The paper halves the rate "at regular intervals": gamma = 0.5.
struct StepLrSchedule {
  double initial_lr = 1e-4;
  double gamma = 0.5;
  int step_epochs = 10;
  // Throws ConfigError: initial_lr > 0, gamma in (0, 1], step_epochs >= 1.
  void validate() const;
  // epoch counts from 0. Throws ConfigError if epoch < 0.
  double at_epoch(int epoch) const;
};

}  // namespace seegrasp::nn
