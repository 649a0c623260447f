#pragma once
// The control tick: the network on one image pair, with the target's share cached.
//
// The target image is the same for many ticks (the paper's target is one fixed disc), so
// set_target() runs the branch on it once and also precomputes the target half of the first
// fully connected layer, W * [f_cur; f_tgt] + b = W_cur * f_cur + (W_tgt * f_tgt + b). A tick,
// predict(current), then runs one branch and the head.
//
// Memory: the session owns all its scratch memory, sized at construction (which runs one warm-up
// pass); set_target() and predict() allocate nothing. It reads the model's weights and never
// writes them: the Model must outlive the session and must not change while the session is used.
// Threading: one session is used by one thread at a time; it runs its own OpenMP team of
// `threads` threads inside each call. Several sessions may share one Model.
#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string_view>

#include "seegrasp/nn/head_precision.hpp"
#include "seegrasp/nn/image.hpp"
#include "seegrasp/nn/kernels.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/nn/profile.hpp"

namespace seegrasp::nn {

// The 4 raw network outputs [vx, vy, vz, width], normalised (see LabelNormalization). A model
// with a yaw output has a fifth: last_outputs().
using RawOutput = std::array<float, 4>;

struct InferenceOptions {
  int threads = 0;  // OpenMP threads per call; 0 = omp_get_max_threads()
  HeadPrecision head_precision = HeadPrecision::F32;
  // Winograd convolutions (fewer multiplications, float32 results within ~1e-6 relative of the
  // direct ones) for the 3x3 and 5x5 layers where they save arithmetic; false: all direct.
  bool winograd = true;
  // Time every stage of predict() per thread (profile()); off in control loops.
  bool profile = false;
  // Input side when the model does not record one (Architecture::input_size == 0).
  int input_size = 0;
  // Throws ConfigError: threads in [0, 256], input_size 0 or in [63, 1024].
  void validate() const;
};

class InferenceSession {
 public:
  // Throws ConfigError if the options or the model fail validation, or the model has no input
  // size and options.input_size is 0.
  explicit InferenceSession(const Model& model, const InferenceOptions& options = {});
  ~InferenceSession();
  InferenceSession(InferenceSession&&) noexcept;
  InferenceSession& operator=(InferenceSession&&) noexcept;

  // Runs the branch on the target and caches its features and the first layer's target half.
  // Throws ConfigError (naming `what`) if the image does not have the session's size and
  // channel count (check_image()). Allocates nothing.
  void set_target(const ImageView& target, std::string_view what = "target image");
  bool has_target() const;

  // One control tick: branch(current) + head, using the cached target. Throws ConfigError if no
  // target is set or the image does not fit (see check_image()). Allocates nothing.
  RawOutput predict(const ImageView& current, std::string_view what = "current image");

  // The full Siamese forward (both branches, no cache; the cached target is left as it was), for
  // validation and parity checks. Same throws as predict(). Allocates nothing.
  RawOutput predict_pair(const ImageView& current, const ImageView& target);

  // Every raw output of the last predict() or predict_pair() (Architecture::outputs() floats:
  // RawOutput's four, then the yaw rate's when the model has it); zeros before the first call.
  std::span<const float> last_outputs() const;

  const Model& model() const;
  int input_size() const;
  int threads() const;
  // The cached target features (feature_size() floats; empty before set_target()).
  std::span<const float> target_features() const;
  // Bytes of scratch memory the session holds (prepared weights and the bf16/int8 head copy
  // included).
  std::size_t workspace_bytes() const;
  // The vector kernels the session runs on (kernel_isa() when it was built) and, per
  // convolution, "direct" or "winograd F(m,r)".
  KernelIsa kernel_isa() const;
  std::string convolution_method(int layer) const;
  // With InferenceOptions::profile: the stages of predict() since construction or the last
  // reset_profile() (empty otherwise).
  SessionProfile profile() const;
  void reset_profile();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace seegrasp::nn
