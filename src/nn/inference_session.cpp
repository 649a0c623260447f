#include "seegrasp/nn/inference_session.hpp"

#include <omp.h>

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "branch.hpp"
#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/nn/threads.hpp"

namespace seegrasp::nn {

int default_threads() { return omp_get_max_threads(); }

void InferenceOptions::validate() const {
  check::in_range("inference_options", "threads", threads, 0, 256);
  if (input_size != 0 && (input_size < kMinInputSize || input_size > kMaxInputSize)) {
    check::fail("inference_options", "input_size", input_size, "0 or a side in [63, 1024]");
  }
}

namespace {

Architecture session_architecture(const Model& model, const InferenceOptions& options) {
  options.validate();
  model.validate();
  Architecture a = model.architecture;
  if (a.input_size == 0) {
    if (options.input_size == 0) {
      throw ConfigError(
          "inference session: the model does not record its input size; set "
          "InferenceOptions::input_size");
    }
    a.input_size = options.input_size;
  }
  return a;
}

}  // namespace

struct InferenceSession::Impl {
  Impl(const Model& m, const InferenceOptions& options)
      : model(&m),
        architecture(session_architecture(m, options)),
        layout(architecture),
        threads(options.threads > 0 ? options.threads : omp_get_max_threads()),
        precision(options.head_precision) {
    const int f = layout.feature_size;
    activations = FloatBuffer(layout.record_floats);
    indices.resize(layout.record_indices);
    features = FloatBuffer(2 * std::size_t(f));
    pair_features = FloatBuffer(2 * std::size_t(f));
    current.bind(layout, activations.data(), indices.data(), features.data());
    target.bind(layout, activations.data(), indices.data(), features.data() + f);
    pair_current.bind(layout, activations.data(), indices.data(), pair_features.data());
    // With two or more threads the pair's branches run side by side, one thread each, so the
    // target's needs its own activations.
    if (threads >= 2) {
      second_activations = FloatBuffer(layout.record_floats);
      second_indices.resize(layout.record_indices);
      pair_target.bind(layout, second_activations.data(), second_indices.data(),
                       pair_features.data() + f);
    } else {
      pair_target.bind(layout, activations.data(), indices.data(), pair_features.data() + f);
    }
    target_half = FloatBuffer(architecture.head_out(0));
    for (int l = 0; l < architecture.head_layers(); ++l) {
      outputs.emplace_back(architecture.head_out(l));
    }
    scratch.resize(threads);
    if (precision == HeadPrecision::Bf16) {
      // Only what a tick reads: the current half of layer 0, all of the later layers.
      for (int l = 0; l < architecture.head_layers(); ++l) {
        const Tensor& w = model->weights.head_weight(l);
        const int rows = architecture.head_out(l);
        const int cols = l == 0 ? f : architecture.head_in(l);
        const int ld = architecture.head_in(l);
        std::vector<std::uint16_t> packed(std::size_t(rows) * cols);
        for (int r = 0; r < rows; ++r) {
          for (int c = 0; c < cols; ++c) {
            packed[std::size_t(r) * cols + c] = layers::to_bf16(w.values[std::size_t(r) * ld + c]);
          }
        }
        head_bf16.push_back(std::move(packed));
      }
    }
    warm_up();
  }

  // One pass of every entry point on a black image sizes each scratch buffer and starts the
  // OpenMP team, so that later calls allocate nothing.
  void warm_up() {
    const int side = architecture.input_size;
    std::vector<std::uint8_t> black(std::size_t(side) * side * architecture.input_channels(), 0);
    const ImageView image{black.data(), side, side, architecture.input_channels()};
    set_target(image, "warm-up image");
    predict(image, "warm-up image");
    predict_pair(image, image);
    has_target = false;
    std::fill(features.begin(), features.end(), 0.0f);
  }

  void load_input(const ImageView& image, const detail::BranchRecord& record,
                  std::string_view what) const {
    image_to_input(image, architecture.input_size, architecture.pixel_format,
                   model->input_normalization, {record.input, layout.input_floats}, what);
  }

  // Runs body(thread, team_size) on `threads` threads. One thread runs it directly: libgomp
  // builds (and allocates) a new team for every 1-thread parallel region, which would break the
  // allocation-free tick. Barriers inside `body` are no-ops then.
  template <typename Body>
  void team(Body&& body) {
    if (threads <= 1) {
      body(0, 1);
      return;
    }
#pragma omp parallel num_threads(threads)
    body(omp_get_thread_num(), omp_get_num_threads());
  }

  void run_branch(const detail::BranchRecord& record) {
    team([&](int t, int n) {
      detail::branch_forward_team(layout, model->weights, record, scratch[t], t, n);
    });
  }

  void set_target(const ImageView& image, std::string_view what) {
    load_input(image, target, what);
    const int f = layout.feature_size;
    const Tensor& w0 = model->weights.head_weight(0);
    const float* b0 = model->weights.head_bias(0).data();
    const int rows = architecture.head_out(0);
    team([&](int t, int n) {
      detail::branch_forward_team(layout, model->weights, target, scratch[t], t, n);
      const detail::Range r = detail::split(rows, n, t, 4);
      std::memcpy(target_half.data() + r.begin, b0 + r.begin, sizeof(float) * (r.end - r.begin));
      layers::gemv(r.end - r.begin, f, w0.data() + std::size_t(r.begin) * 2 * f + f, 2 * f,
                   features.data() + f, target_half.data() + r.begin, /*accumulate=*/true);
    });
    has_target = true;
  }

  // The head on `x`, the concatenated [current, target] features. `cached`: layer 0 reads only
  // the current half and starts from target_half.
  RawOutput head(const float* x, bool cached) {
    const int f = layout.feature_size;
    const int layers_count = architecture.head_layers();
    const bool bf16 = cached && precision == HeadPrecision::Bf16;
    team([&](int t, int n) {
      const float* in = x;
      for (int l = 0; l < layers_count; ++l) {
        const int rows = architecture.head_out(l);
        const int ld = architecture.head_in(l);
        const int cols = (l == 0 && cached) ? f : ld;
        float* out = outputs[l].data();
        // The 4-wide output layer is not worth splitting.
        const detail::Range r = l + 1 == layers_count ? detail::Range{t == 0 ? 0 : rows, rows}
                                                      : detail::split(rows, n, t, 4);
        const int count = r.end - r.begin;
        if (count > 0) {
          const float* start =
              (l == 0 && cached) ? target_half.data() : model->weights.head_bias(l).data();
          std::memcpy(out + r.begin, start + r.begin, sizeof(float) * count);
          if (bf16) {
            layers::gemv_bf16(count, cols, head_bf16[l].data() + std::size_t(r.begin) * cols, cols,
                              in, out + r.begin, true);
          } else {
            layers::gemv(count, cols,
                         model->weights.head_weight(l).data() + std::size_t(r.begin) * ld, ld, in,
                         out + r.begin, true);
          }
          if (l + 1 < layers_count) {
            for (int i = r.begin; i < r.end; ++i) out[i] = out[i] > 0.0f ? out[i] : 0.0f;
          }
        }
#pragma omp barrier
        in = out;
      }
    });
    const float* y = outputs.back().data();
    return {y[0], y[1], y[2], y[3]};
  }

  RawOutput predict(const ImageView& image, std::string_view what) {
    if (!has_target) throw ConfigError("inference session: predict() before set_target()");
    load_input(image, current, what);
    run_branch(current);
    return head(features.data(), /*cached=*/true);
  }

  RawOutput predict_pair(const ImageView& current_image, const ImageView& target_image) {
    load_input(target_image, pair_target, "target image");
    if (threads >= 2) {
      load_input(current_image, pair_current, "current image");
      // Two whole branches, one per thread, need no barrier inside the branch.
#pragma omp parallel for schedule(static, 1) num_threads(2)
      for (int i = 0; i < 2; ++i) {
        detail::branch_forward(layout, model->weights, i == 0 ? pair_current : pair_target,
                               scratch[omp_get_thread_num()]);
      }
    } else {
      // One activation arena: the target's pass must end before the current image is loaded.
      run_branch(pair_target);
      load_input(current_image, pair_current, "current image");
      run_branch(pair_current);
    }
    return head(pair_features.data(), /*cached=*/false);
  }

  const Model* model;
  Architecture architecture;
  detail::BranchLayout layout;
  int threads;
  HeadPrecision precision;
  // One activation arena serves every branch pass (inference keeps only the features).
  FloatBuffer activations;
  std::vector<std::int32_t> indices;
  FloatBuffer second_activations;  // predict_pair's target branch when it runs beside the current
  std::vector<std::int32_t> second_indices;
  FloatBuffer features;       // [current | cached target]
  FloatBuffer pair_features;  // [current | target] of predict_pair()
  detail::BranchRecord current, target, pair_current, pair_target;
  FloatBuffer target_half;  // b0 + W0[:, F:2F] * f_target
  std::vector<FloatBuffer> outputs;
  std::vector<std::vector<std::uint16_t>> head_bf16;
  std::vector<layers::Scratch> scratch;
  bool has_target = false;
};

InferenceSession::InferenceSession(const Model& model, const InferenceOptions& options)
    : impl_(std::make_unique<Impl>(model, options)) {}
InferenceSession::~InferenceSession() = default;
InferenceSession::InferenceSession(InferenceSession&&) noexcept = default;
InferenceSession& InferenceSession::operator=(InferenceSession&&) noexcept = default;

void InferenceSession::set_target(const ImageView& target, std::string_view what) {
  impl_->set_target(target, what);
}
bool InferenceSession::has_target() const { return impl_->has_target; }
RawOutput InferenceSession::predict(const ImageView& current, std::string_view what) {
  return impl_->predict(current, what);
}
RawOutput InferenceSession::predict_pair(const ImageView& current, const ImageView& target) {
  return impl_->predict_pair(current, target);
}
const Model& InferenceSession::model() const { return *impl_->model; }
int InferenceSession::input_size() const { return impl_->architecture.input_size; }
int InferenceSession::threads() const { return impl_->threads; }
std::span<const float> InferenceSession::target_features() const {
  if (!impl_->has_target) return {};
  return {impl_->features.data() + impl_->layout.feature_size,
          std::size_t(impl_->layout.feature_size)};
}
std::size_t InferenceSession::workspace_bytes() const {
  const Impl& i = *impl_;
  std::size_t bytes = (i.activations.size() + i.second_activations.size() + i.features.size() +
                       i.pair_features.size() + i.target_half.size()) *
                          sizeof(float) +
                      (i.indices.size() + i.second_indices.size()) * sizeof(std::int32_t);
  for (const auto& o : i.outputs) bytes += o.size() * sizeof(float);
  for (const auto& h : i.head_bf16) bytes += h.size() * sizeof(std::uint16_t);
  for (const auto& s : i.scratch) bytes += s.bytes();
  return bytes;
}

}  // namespace seegrasp::nn
