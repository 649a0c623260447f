#include "seegrasp/nn/inference_session.hpp"

#include <omp.h>

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "branch.hpp"
#include "branch_plan.hpp"
#include "kernel_table.hpp"
#include "profiler.hpp"
#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/nn/half.hpp"
#include "seegrasp/nn/threads.hpp"

namespace seegrasp::nn {

int default_threads() { return omp_get_max_threads(); }

void InferenceOptions::validate() const {
  check::in_range("inference_options", "threads", threads, 0, 256);
  if (input_size != 0 && (input_size < kMinInputSize || input_size > kMaxInputSize)) {
    check::fail("inference_options", "input_size", input_size, "0 or a side in [63, 1024]");
  }
}

std::string_view head_precision_name(HeadPrecision precision) {
  switch (precision) {
    case HeadPrecision::Bf16:
      return "bf16";
    case HeadPrecision::Int8:
      return "int8";
    default:
      return "f32";
  }
}

HeadPrecision parse_head_precision(std::string_view name, std::string_view what) {
  for (const HeadPrecision p : {HeadPrecision::F32, HeadPrecision::Bf16, HeadPrecision::Int8}) {
    if (name == head_precision_name(p)) return p;
  }
  throw ConfigError(std::string(what) + " = \"" + std::string(name) +
                    "\": expected f32, bf16 or int8");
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
        precision(options.head_precision),
        kernels(&detail::active_kernels()),
        plan(layout, m.weights, *kernels, {.winograd = options.winograd}) {
    if (options.profile) {
      std::vector<std::string> stages = detail::BranchPlan::stage_names();
      head_stage = static_cast<int>(stages.size());
      for (int l = 0; l < architecture.head_layers(); ++l) {
        stages.push_back("head layer " + std::to_string(l));
        stages.push_back("head layer " + std::to_string(l) + " wait");
      }
      load_stage = static_cast<int>(stages.size());
      stages.push_back("load image");
      profiler = std::make_unique<detail::Profiler>(threads, std::move(stages));
    }
    const int f = layout.feature_size;
    arena = FloatBuffer(plan.arena_floats());  // zeros: the maps' padding
    features = FloatBuffer(2 * std::size_t(f));
    pair_features = FloatBuffer(2 * std::size_t(f));
    shared = FloatBuffer(plan.shared_floats());
    target_half = FloatBuffer(architecture.head_out(0));
    for (int l = 0; l < architecture.head_layers(); ++l) {
      outputs.emplace_back(architecture.head_out(l));
    }
    if (precision != HeadPrecision::F32) {
      // Only what a tick reads: the current half of layer 0, all of the later layers.
      for (int l = 0; l < architecture.head_layers(); ++l) {
        const Tensor& w = model->weights.head_weight(l);
        const int rows = architecture.head_out(l);
        const int cols = l == 0 ? f : architecture.head_in(l);
        const int ld = architecture.head_in(l);
        if (precision == HeadPrecision::Bf16) {
          std::vector<std::uint16_t> packed(std::size_t(rows) * cols);
          for (int r = 0; r < rows; ++r) {
            for (int c = 0; c < cols; ++c) {
              packed[std::size_t(r) * cols + c] = f32_to_bf16(w.values[std::size_t(r) * ld + c]);
            }
          }
          head_bf16.push_back(std::move(packed));
        } else {
          std::vector<std::int8_t> q(std::size_t(rows) * cols);
          std::vector<float> scale(rows);
          layers::quantize_rows_int8(rows, cols, w.data(), ld, q.data(), scale.data());
          head_int8.push_back(std::move(q));
          head_scale.push_back(std::move(scale));
        }
      }
    }
    warm_up();
    if (profiler) profiler->reset();
  }

  // One pass of every entry point on a black image starts the OpenMP team, so that later calls
  // allocate nothing.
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

  void load_input(const ImageView& image, std::string_view what) {
    plan.load(image, architecture.pixel_format, model->input_normalization, arena.data(), what);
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

  // The branch on the loaded image; its features into `out`.
  void branch(float* out, int t, int n, detail::Profiler::Clock& clock) {
    plan.forward(arena.data(), shared.data(), out, t, n, clock);
  }

  void set_target(const ImageView& image, std::string_view what) {
    load_input(image, what);
    const int f = layout.feature_size;
    const Tensor& w0 = model->weights.head_weight(0);
    const float* b0 = model->weights.head_bias(0).data();
    const int rows = architecture.head_out(0);
    team([&](int t, int n) {
      detail::Profiler::Clock clock(nullptr, t);
      branch(features.data() + f, t, n, clock);
      const detail::Range r = detail::split(rows, n, t, 4);
      std::memcpy(target_half.data() + r.begin, b0 + r.begin, sizeof(float) * (r.end - r.begin));
      kernels->gemv_f32(r.end - r.begin, f, w0.data() + std::size_t(r.begin) * 2 * f + f, 2 * f,
                        features.data() + f, target_half.data() + r.begin, /*accumulate=*/true);
    });
    has_target = true;
  }

  // The head on `x`, the concatenated [current, target] features, on thread t of n. `cached`:
  // layer 0 reads only the current half and starts from target_half (and the head copy of the
  // session's precision is used).
  void head(const float* x, bool cached, int t, int n, detail::Profiler::Clock& clock) {
    const int f = layout.feature_size;
    const int layers_count = architecture.head_layers();
    const HeadPrecision p = cached ? precision : HeadPrecision::F32;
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
        const std::size_t first = std::size_t(r.begin) * cols;
        if (p == HeadPrecision::Bf16) {
          kernels->gemv_bf16(count, cols, head_bf16[l].data() + first, cols, in, out + r.begin,
                             true);
        } else if (p == HeadPrecision::Int8) {
          kernels->gemv_s8(count, cols, head_int8[l].data() + first, cols,
                           head_scale[l].data() + r.begin, in, out + r.begin, true);
        } else {
          kernels->gemv_f32(count, cols,
                            model->weights.head_weight(l).data() + std::size_t(r.begin) * ld, ld,
                            in, out + r.begin, true);
        }
        if (l + 1 < layers_count) {
          for (int i = r.begin; i < r.end; ++i) out[i] = out[i] > 0.0f ? out[i] : 0.0f;
        }
      }
      clock.lap(head_stage + 2 * l);
#pragma omp barrier
      clock.lap(head_stage + 2 * l + 1);
      in = out;
    }
  }

  RawOutput result() const {
    const float* y = outputs.back().data();
    return {y[0], y[1], y[2], y[3]};
  }

  RawOutput predict(const ImageView& image, std::string_view what) {
    if (!has_target) throw ConfigError("inference session: predict() before set_target()");
    if (profiler) profiler->begin_call();
    detail::Profiler::Clock load_clock(profiler.get(), 0);
    load_input(image, what);
    load_clock.lap(load_stage);
    // One parallel region per tick: the branch and the head share the team.
    team([&](int t, int n) {
      detail::Profiler::Clock clock(profiler.get(), t);
      branch(features.data(), t, n, clock);
      head(features.data(), /*cached=*/true, t, n, clock);
    });
    if (profiler) profiler->end_call();
    return result();
  }

  RawOutput predict_pair(const ImageView& current_image, const ImageView& target_image) {
    // Both images are checked before anything runs; one activation arena serves both branches.
    check(current_image, "current image");
    load_input(target_image, "target image");
    const int f = layout.feature_size;
    team([&](int t, int n) {
      detail::Profiler::Clock clock(nullptr, t);
      branch(pair_features.data() + f, t, n, clock);
      if (t == 0) load_input(current_image, "current image");
#pragma omp barrier
      branch(pair_features.data(), t, n, clock);
      head(pair_features.data(), /*cached=*/false, t, n, clock);
    });
    return result();
  }

  void check(const ImageView& image, std::string_view what) const {
    const std::string problem =
        check_image(image, architecture.input_size, architecture.pixel_format);
    if (!problem.empty()) throw ConfigError(std::string(what) + ": " + problem);
  }

  const Model* model;
  Architecture architecture;
  detail::BranchLayout layout;
  int threads;
  HeadPrecision precision;
  const detail::KernelTable* kernels;
  detail::BranchPlan plan;
  // One activation arena serves every branch pass (inference keeps only the features).
  FloatBuffer arena;
  FloatBuffer features;       // [current | cached target]
  FloatBuffer pair_features;  // [current | target] of predict_pair()
  FloatBuffer shared;         // the branch plan's team workspace
  FloatBuffer target_half;       // b0 + W0[:, F:2F] * f_target
  std::vector<FloatBuffer> outputs;
  std::vector<std::vector<std::uint16_t>> head_bf16;
  std::vector<std::vector<std::int8_t>> head_int8;
  std::vector<std::vector<float>> head_scale;
  bool has_target = false;
  std::unique_ptr<detail::Profiler> profiler;  // with InferenceOptions::profile
  int head_stage = 0, load_stage = 0;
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

std::span<const float> InferenceSession::last_outputs() const {
  const FloatBuffer& y = impl_->outputs.back();
  return {y.data(), y.size()};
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
  std::size_t bytes = (i.arena.size() + i.features.size() + i.pair_features.size() +
                       i.target_half.size() + i.shared.size()) *
                      sizeof(float);
  for (const auto& o : i.outputs) bytes += o.size() * sizeof(float);
  for (const auto& h : i.head_bf16) bytes += h.size() * sizeof(std::uint16_t);
  for (const auto& h : i.head_int8) bytes += h.size();
  for (const auto& h : i.head_scale) bytes += h.size() * sizeof(float);
  for (int l = 0; l < kConvLayers; ++l) {
    const detail::ConvPlan& p = i.plan.conv(l);
    bytes += (p.packed.size() + p.u.size()) * sizeof(float);
  }
  return bytes;
}

SessionProfile InferenceSession::profile() const {
  return impl_->profiler ? impl_->profiler->report() : SessionProfile{};
}

void InferenceSession::reset_profile() {
  if (impl_->profiler) impl_->profiler->reset();
}

KernelIsa InferenceSession::kernel_isa() const { return impl_->kernels->isa; }

std::string InferenceSession::convolution_method(int layer) const {
  if (layer < 0 || layer >= kConvLayers) {
    throw ConfigError("inference session: convolution_method(" + std::to_string(layer) +
                      "): expected a layer in [0, " + std::to_string(kConvLayers - 1) + "]");
  }
  const detail::ConvPlan& p = impl_->plan.conv(layer);
  if (p.method == detail::ConvMethod::Direct) return "direct";
  return "winograd F(" + std::to_string(p.geometry.m) + "," + std::to_string(p.geometry.r) + ")";
}

}  // namespace seegrasp::nn
