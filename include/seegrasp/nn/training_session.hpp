#pragma once
// One training step's forward and backward pass, for the trainer.
//
// Loss: Eq. 4 = torch.nn.MSELoss() (mean over the batch and the 4 outputs) between the raw
// outputs and the normalised labels. Gradients of that loss are *added* to a Gradients object
// (same layout as the weights); the caller zeroes it (Parameters::set_zero) or accumulates
// several batches, then calls an optimiser (optimizer.hpp).
//
// Shared target: when every pair of the batch has the same target image (one target given, or
// the same pointer B times) the target branch runs once per batch: its features feed every
// sample and its backward pass gets the sum of the samples' gradients, which is exactly the
// gradient of the batch with the target repeated. Per-sample targets run B target branches.
//
// Determinism: for the same weights, batch, dropout seed and precision the loss and the gradients
// are bit-identical whatever the thread count. Work is cut into pieces that do not depend on the
// thread count (groups of 8 consecutive images per branch task, fixed column blocks for the
// head's GEMMs, 8 fixed gradient lanes summed in lane order), and every reduction runs in a
// fixed order.
//
// Memory: the session owns its workspace (activations of every image of the batch, per-thread
// scratch); it grows on the first batch of a given size and is then reused, so steady-state
// steps allocate nothing. Weights are only read.
// Threading: one session is used by one thread at a time; each call runs an OpenMP team.
#include <array>
#include <cstdint>
#include <memory>
#include <span>

#include "seegrasp/nn/architecture.hpp"
#include "seegrasp/nn/image.hpp"
#include "seegrasp/nn/parameters.hpp"
#include "seegrasp/nn/profile.hpp"
#include "seegrasp/nn/training_precision.hpp"

namespace seegrasp::nn {

struct TrainingOptions {
  int threads = 0;  // OpenMP threads per call; 0 = omp_get_max_threads()
  // What forward_backward()'s matrix products multiply in (training_precision.hpp); evaluate()
  // always multiplies in float32, as inference does.
  TrainingPrecision precision = TrainingPrecision::F32;
  // Time every stage of forward_backward() (profile()); for benchmarks.
  bool profile = false;
  // Throws ConfigError: threads in [0, 256]; precision bf16 on a CPU without AVX-512 BF16.
  void validate() const;
};

// A batch of B image pairs and their labels. Images must have the architecture's size and pixel
// format. The spans are only read during the call.
struct TrainingBatch {
  std::span<const ImageView> current;            // B images
  std::span<const ImageView> target;             // 1 image (shared by all pairs) or B images
  std::span<const std::array<float, 4>> labels;  // B normalised labels [vx, vy, vz, width]
  // B normalised yaw-rate labels, exactly when the architecture has the yaw output and labels
  // are given. The loss is the mean squared error over all outputs of all pairs.
  std::span<const float> yaw_labels;
};

class TrainingSession {
 public:
  // Throws ConfigError if architecture (input_size > 0 required), normalization or options fail
  // validation.
  TrainingSession(const Architecture& architecture, const InputNormalization& normalization,
                  const TrainingOptions& options = {});
  ~TrainingSession();
  TrainingSession(TrainingSession&&) noexcept;
  TrainingSession& operator=(TrainingSession&&) noexcept;

  // Forward and backward on `batch`: returns the MSE loss and adds its gradient to `gradients`.
  // Dropout (Architecture::dropout > 0) draws the mask of sample i, hidden layer l from
  // Rng::for_item(dropout_seed, i * head_layers + l): pass a new seed each step.
  // Throws ConfigError if the batch is empty or inconsistent (sizes, image shapes, label count)
  // or the weights/gradients do not have the architecture's layout.
  double forward_backward(const Parameters& weights, const TrainingBatch& batch,
                          Gradients& gradients, std::uint64_t dropout_seed = 0);

  // Forward only, no dropout. Writes the raw outputs to `outputs` (if not empty: B entries) and,
  // for a yaw model, the yaw outputs to `yaw_outputs` (if not empty: B entries); returns the MSE
  // loss against batch.labels (0 when labels is empty). Same throws.
  double evaluate(const Parameters& weights, const TrainingBatch& batch,
                  std::span<std::array<float, 4>> outputs = {},
                  std::span<float> yaw_outputs = {});

  const Architecture& architecture() const;
  int threads() const;
  TrainingPrecision precision() const;
  // Bytes of workspace held now.
  std::size_t workspace_bytes() const;
  // With TrainingOptions::profile: the stages of forward_backward() since construction or the
  // last reset_profile() (empty otherwise). Stages timed around a whole parallel loop ("head
  // ...", "target half", "loss", "gradient lanes") count the same time for every thread.
  SessionProfile profile() const;
  void reset_profile();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace seegrasp::nn
