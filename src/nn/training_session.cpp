#include "seegrasp/nn/training_session.hpp"

#include <omp.h>

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "branch.hpp"
#include "kernel_table.hpp"
#include "training_branch.hpp"
#include "profiler.hpp"
#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/nn/kernels.hpp"

namespace seegrasp::nn {

void TrainingOptions::validate() const {
  check::in_range("training_options", "threads", threads, 0, 256);
  if (!training_precision_supported(precision)) {
    throw ConfigError("training_options.precision = " +
                      std::string(training_precision_name(precision)) +
                      ": this CPU has no bf16 products (AVX-512 BF16); expected fp32 here (" +
                      kernel_report() + ")");
  }
}

namespace {

// Branch gradients are accumulated in this many lanes (image i goes to lane i % kLanes, images in
// increasing order) and the lanes are summed in order: the same arithmetic for any thread count.
constexpr int kLanes = 8;
// The head's GEMMs are cut into column blocks that the threads share, about two per thread: each
// block packs the whole left operand again, so fewer, wider blocks pack less. (Every output
// element is a sum over k in a fixed order wherever its block falls, so results do not depend
// on the blocks, and the block width may follow the thread count.)
int head_block(int n, int threads) {
  const int per = (n + 2 * threads - 1) / (2 * threads);
  return std::max(64, (per + 63) / 64 * 64);
}
int block_count(int n, int block) { return (n + block - 1) / block; }

}  // namespace

struct TrainingSession::Impl {
  Impl(const Architecture& a, const InputNormalization& n, const TrainingOptions& options)
      : architecture(a),
        normalization(n),
        layout(checked(a, n, options)),
        branch(layout, detail::active_kernels()) {
    threads = options.threads > 0 ? options.threads : omp_get_max_threads();
    precision = options.precision;
    feature_size = layout.feature_size;
    head_layers = architecture.head_layers();
    scratch.resize(threads);
    thread_work.assign(threads, FloatBuffer(branch.work_floats()));
    if (precision == TrainingPrecision::Bf16) {
      for (int t = 0; t < threads; ++t) {
        bf16_maps.emplace_back(branch.bf16_map_words());
        bf16_pairs.emplace_back(branch.pair_words());
        bf16_dy_pairs.emplace_back(branch.dy_pair_words());
      }
    }
    lane_gradients.assign(kLanes, FloatBuffer(branch.gradient_floats()));
    shared_features = FloatBuffer(feature_size);
    shared_gradient = FloatBuffer(feature_size);
    target_half = FloatBuffer(architecture.head_out(0));
    column_sum = FloatBuffer(architecture.head_out(0));
    if (options.profile) {
      std::vector<std::string> stages;
      for (int i = 1; i <= kConvLayers; ++i) stages.push_back("forward conv" + std::to_string(i));
      stages.push_back("forward pools");
      stages.push_back("forward load images");
      stages.push_back("forward wait");
      stages.push_back("target half");
      for (int l = 0; l < head_layers; ++l) stages.push_back("head forward layer " + std::to_string(l));
      stages.push_back("loss");
      for (int l = head_layers - 1; l >= 0; --l) {
        stages.push_back("head backward layer " + std::to_string(l));
      }
      for (int i = 1; i <= kConvLayers; ++i) {
        stages.push_back("backward conv" + std::to_string(i) + " weights");
        stages.push_back("backward conv" + std::to_string(i) + " inputs");
      }
      stages.push_back("backward pools and relu");
      stages.push_back("backward wait");
      stages.push_back("gradient lanes");
      profiler = std::make_unique<detail::Profiler>(threads, std::move(stages));
    }
  }

  layers::Products training_products() const {
    return precision == TrainingPrecision::Bf16 ? layers::Products::Bf16 : layers::Products::F32;
  }

  // Stage numbers (the order above).
  int stage_forward() const { return 0; }
  int stage_forward_load() const { return kConvLayers + 1; }
  int stage_forward_wait() const { return kConvLayers + 2; }
  int stage_target_half() const { return kConvLayers + 3; }
  int stage_head_forward(int l) const { return kConvLayers + 4 + l; }
  int stage_loss() const { return kConvLayers + 4 + head_layers; }
  int stage_head_backward(int l) const { return kConvLayers + 5 + head_layers + (head_layers - 1 - l); }
  int stage_backward() const { return kConvLayers + 5 + 2 * head_layers; }
  int stage_backward_wait() const { return stage_backward() + 2 * kConvLayers + 1; }
  int stage_lanes() const { return stage_backward_wait() + 1; }

  static const Architecture& checked(const Architecture& a, const InputNormalization& n,
                                     const TrainingOptions& options) {
    a.validate();
    n.validate();
    options.validate();
    if (a.input_size == 0) {
      throw ConfigError("training session: architecture.input_size = 0: expected the input side");
    }
    return a;
  }

  // The profile's operation counts for one step (2 per multiply-add, convolutions counted as
  // direct ones): what each stage's GFLOP/s are computed from.
  void count_flops(int b, bool shared) {
    const double items = b + (shared ? 1 : b), f = feature_size;
    for (int i = 0; i < kConvLayers; ++i) {
      const double macs = double(layout.conv[i].weight_size()) * layout.conv[i].positions();
      profiler->add_flops(stage_forward() + i, 2 * items * macs);
      // Weight gradient, and the input gradient except for the images themselves.
      profiler->add_flops(stage_backward() + 2 * i, 2 * items * macs);
      if (i > 0) profiler->add_flops(stage_backward() + 2 * i + 1, 2 * items * macs);
    }
    const double out0 = architecture.head_out(0);
    if (shared) profiler->add_flops(stage_target_half(), 2 * f * out0);
    for (int l = 0; l < head_layers; ++l) {
      const double out = architecture.head_out(l);
      const double depth = (l == 0 && shared) ? f : architecture.head_in(l);
      profiler->add_flops(stage_head_forward(l), 2 * double(b) * depth * out);
      // Weight and input gradients of the per-sample columns (+ the shared target's share).
      double backward = 4 * double(b) * depth * out;
      if (l == 0 && shared) backward += 4 * f * out;
      profiler->add_flops(stage_head_backward(l), backward);
    }
  }

  // ---- workspace ----------------------------------------------------------------------------
  void reserve(int batch, int items) {
    const int f = feature_size;
    if (items > item_capacity) {
      // Zeroed: the maps' padding is never written again.
      record_floats = FloatBuffer(branch.record_floats() * std::size_t(items));
      record_indices.assign(branch.record_indices() * std::size_t(items), 0);
      item_capacity = items;
    }
    if (batch > batch_capacity) {
      head_input = FloatBuffer(std::size_t(batch) * 2 * f);
      head_input_gradient = FloatBuffer(std::size_t(batch) * 2 * f);
      outputs.clear();
      masks.clear();
      int widest = 1;
      for (int l = 0; l < head_layers; ++l) {
        outputs.emplace_back(std::size_t(batch) * architecture.head_out(l));
        masks.emplace_back(l + 1 < head_layers ? std::size_t(batch) * architecture.head_out(l) : 0);
        widest = std::max(widest, architecture.head_out(l));
      }
      gradient_a = FloatBuffer(std::size_t(batch) * widest);
      gradient_b = FloatBuffer(std::size_t(batch) * widest);
      labels = FloatBuffer(std::size_t(batch) * architecture.outputs());
      batch_capacity = batch;
      size_scratch(batch);
    }
  }

  // Any thread may run any head block, so every scratch is sized for the largest request of
  // the step up front (the GEMM's own packing blocks bound what any block takes): steady-state
  // steps then never allocate.
  void size_scratch(int batch) {
    (void)batch;
    std::size_t packing = layers::gemm_packing_floats(1 << 20, 1 << 20, 1 << 20);
    if (precision == TrainingPrecision::Bf16) {
      packing = std::max(packing, layers::gemm_packing_floats(1 << 20, 1 << 20, 1 << 20,
                                                              layers::Products::Bf16));
    }
    for (auto& s : scratch) s.packing(packing);
  }

  // Item i's features: currents are items 0..B-1 (head_input row i, first half); targets follow
  // (shared: one item whose features go to shared_features; per-sample: row i, second half).
  float* features_of(int item, int batch, bool shared) {
    const int f = feature_size;
    if (item < batch) return head_input.data() + std::size_t(item) * 2 * f;
    if (shared) return shared_features.data();
    return head_input.data() + std::size_t(item - batch) * 2 * f + f;
  }
  // The same for the features' gradients.
  const float* feature_gradient_of(int item, int batch, bool shared) const {
    const int f = feature_size;
    if (item < batch) return head_input_gradient.data() + std::size_t(item) * 2 * f;
    if (shared) return shared_gradient.data();
    return head_input_gradient.data() + std::size_t(item - batch) * 2 * f + f;
  }

  // ---- checks ---------------------------------------------------------------------------------
  bool check_batch(const TrainingBatch& batch, bool need_labels) const {
    const std::size_t b = batch.current.size();
    if (b == 0) throw ConfigError("training batch: no current images");
    if (b > 1 << 20) throw ConfigError("training batch: more than 2^20 pairs");
    if (batch.target.size() != 1 && batch.target.size() != b) {
      throw ConfigError("training batch: " + std::to_string(batch.target.size()) +
                        " target images for " + std::to_string(b) +
                        " current images: expected 1 (shared) or one per pair");
    }
    if ((need_labels || !batch.labels.empty()) && batch.labels.size() != b) {
      throw ConfigError("training batch: " + std::to_string(batch.labels.size()) + " labels for " +
                        std::to_string(b) + " pairs");
    }
    const std::size_t yaw_wanted = architecture.yaw_output && !batch.labels.empty() ? b : 0;
    if (batch.yaw_labels.size() != yaw_wanted) {
      throw ConfigError("training batch: " + std::to_string(batch.yaw_labels.size()) +
                        " yaw labels for " + std::to_string(b) + " pairs: expected " +
                        std::to_string(yaw_wanted) +
                        (architecture.yaw_output ? " (the network has a yaw output)"
                                                 : " (the network has no yaw output)"));
    }
    const auto check = [&](const ImageView& image, const char* which, std::size_t i) {
      const std::string problem =
          check_image(image, architecture.input_size, architecture.pixel_format);
      if (!problem.empty()) {
        throw ConfigError("training batch: " + std::string(which) + "[" + std::to_string(i) +
                          "]: " + problem);
      }
    };
    for (std::size_t i = 0; i < b; ++i) check(batch.current[i], "current", i);
    for (std::size_t i = 0; i < batch.target.size(); ++i) check(batch.target[i], "target", i);
    bool shared = true;
    for (const auto& t : batch.target) {
      shared = shared && t.data == batch.target[0].data && t.stride() == batch.target[0].stride();
    }
    return shared;
  }

  void check_weights(const Parameters& weights) const {
    if (!weights.matches(architecture)) {
      throw ConfigError("training session: the weights do not have the architecture's layout");
    }
  }

  // ---- forward ----------------------------------------------------------------------------------
  // Branches for every item, then the head. Leaves the raw outputs in outputs.back().
  void forward(const Parameters& w, const TrainingBatch& batch, bool shared, bool train,
               std::uint64_t dropout_seed) {
    const int b = static_cast<int>(batch.current.size());
    const layers::Products products = train ? training_products() : layers::Products::F32;
    const int items = b + (shared ? 1 : b);
    reserve(b, items);
    detail::Profiler* prof = train ? profiler.get() : nullptr;
    forward_branches(w, batch, shared, products, prof);
    detail::Profiler::Clock team_clock(prof, 0);
    if (shared) forward_target_share(w);
    team_clock.lap_team(stage_target_half());
    for (int l = 0; l < head_layers; ++l) {
      forward_head_layer(w, l, b, shared, products);
      if (l + 1 < head_layers) relu_and_dropout(l, b, train, dropout_seed);
      team_clock.lap_team(stage_head_forward(l));
    }
  }

  // Groups of kGroup consecutive items (the current images, then the target or targets), each
  // run layer by layer by one thread; the features land in head_input / shared_features.
  void forward_branches(const Parameters& w, const TrainingBatch& batch, bool shared,
                        layers::Products products, detail::Profiler* prof) {
    const int b = static_cast<int>(batch.current.size());
    const int items = b + (shared ? 1 : b);
    const int groups = (items + detail::kGroup - 1) / detail::kGroup;
    branch.prepare(w, products);
#pragma omp parallel num_threads(threads)
    {
      detail::Profiler::Clock clock(prof, omp_get_thread_num());
      const detail::Bf16Work work = bf16_work(omp_get_thread_num());
      const detail::Bf16Work* bf16 = products == layers::Products::Bf16 ? &work : nullptr;
#pragma omp for schedule(dynamic, 1) nowait
      for (int group = 0; group < groups; ++group) {
        const int first = group * detail::kGroup, count = std::min(detail::kGroup, items - first);
        float* features[detail::kGroup];
        for (int g = 0; g < count; ++g) {
          const int item = first + g;
          features[g] = features_of(item, b, shared);
          const ImageView& image = item < b ? batch.current[item] : batch.target[item - b];
          branch.load(image, architecture.pixel_format, normalization, record_at(item),
                      "training batch image");
        }
        clock.lap(stage_forward_load());
        branch.forward(w, record_at(first), indices_at(first), count, features, bf16, clock,
                       stage_forward());
      }
#pragma omp barrier
      clock.lap(stage_forward_wait());
    }
  }

  // The target's share of head layer 0, once for the batch: b0 + W0[:, F:2F] f_target.
  void forward_target_share(const Parameters& w) {
    const int f = feature_size;
    const int out0 = architecture.head_out(0);
    const float* w0 = w.head_weight(0).data();
    const float* b0 = w.head_bias(0).data();
    const int blk_w = head_block(out0, threads);
#pragma omp parallel for schedule(static) num_threads(threads)
    for (int blk = 0; blk < block_count(out0, blk_w); ++blk) {
      const int o0 = blk * blk_w, o1 = std::min(out0, o0 + blk_w);
      std::memcpy(target_half.data() + o0, b0 + o0, sizeof(float) * (o1 - o0));
      layers::gemv(o1 - o0, f, w0 + std::size_t(o0) * 2 * f + f, 2 * f, shared_features.data(),
                   target_half.data() + o0, true);
    }
  }

  // outputs[l] = bias (or the target's share) + x W_l^T, in column blocks over the threads.
  void forward_head_layer(const Parameters& w, int l, int b, bool shared,
                          layers::Products products) {
    const int f = feature_size;
    const int in = architecture.head_in(l), out = architecture.head_out(l);
    // Layer 0 reads the [current | target] rows of head_input (only the current half when the
    // target is shared); later layers the previous output.
    const float* x = l == 0 ? head_input.data() : outputs[l - 1].data();
    const int ldx = l == 0 ? 2 * f : in;
    const int depth = (l == 0 && shared) ? f : in;
    const float* start = (l == 0 && shared) ? target_half.data() : w.head_bias(l).data();
    const float* weight = w.head_weight(l).data();
    float* y = outputs[l].data();
    const int blk_w = head_block(out, threads);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int blk = 0; blk < block_count(out, blk_w); ++blk) {
      const int o0 = blk * blk_w, o1 = std::min(out, o0 + blk_w);
      for (int n = 0; n < b; ++n) {
        std::memcpy(y + std::size_t(n) * out + o0, start + o0, sizeof(float) * (o1 - o0));
      }
      layers::gemm(false, true, b, o1 - o0, depth, 1.0f, x, ldx, weight + std::size_t(o0) * in,
                   in, 1.0f, y + o0, out, scratch[omp_get_thread_num()], products);
    }
  }

  // A hidden layer's ReLU, then (training only) its dropout with a mask seeded per item and layer.
  void relu_and_dropout(int l, int b, bool train, std::uint64_t dropout_seed) {
    const int out = architecture.head_out(l);
    float* y = outputs[l].data();
    const float p = static_cast<float>(architecture.dropout);
    const bool drop = train && p > 0.0f;
    float* mask = masks[l].data();
#pragma omp parallel for schedule(static) num_threads(threads)
    for (int n = 0; n < b; ++n) {
      float* row = y + std::size_t(n) * out;
      for (int o = 0; o < out; ++o) row[o] = row[o] > 0.0f ? row[o] : 0.0f;
      if (drop) {
        Rng rng = Rng::for_item(dropout_seed, std::uint64_t(n) * head_layers + l);
        float* m = mask + std::size_t(n) * out;
        layers::dropout_mask(p, rng, {m, std::size_t(out)});
        for (int o = 0; o < out; ++o) row[o] *= m[o];
      }
    }
  }

  double loss(const TrainingBatch& batch, float* d_output) {
    const int b = static_cast<int>(batch.current.size());
    const int width = architecture.outputs();
    for (int n = 0; n < b; ++n) {
      float* row = labels.data() + std::size_t(n) * width;
      std::memcpy(row, batch.labels[n].data(), sizeof(float) * kOutputs);
      if (architecture.yaw_output) row[kYawOutput] = batch.yaw_labels[n];
    }
    const std::size_t count = std::size_t(b) * width;
    return layers::mse_loss({outputs.back().data(), count}, {labels.data(), count},
                            d_output ? std::span<float>(d_output, count) : std::span<float>());
  }

  // ---- backward ---------------------------------------------------------------------------------
  void backward(const Parameters& w, const TrainingBatch& batch, bool shared, Gradients& g) {
    const int b = static_cast<int>(batch.current.size());
    const bool drop = architecture.dropout > 0.0;
    float* dz = gradient_a.data();  // gradient at the current layer's output (pre-activation)
    float* da = gradient_b.data();  // gradient at its input
    detail::Profiler::Clock team_clock(profiler.get(), 0);
    loss_gradient_into(dz, batch);
    team_clock.lap_team(stage_loss());
    for (int l = head_layers - 1; l >= 0; --l) {
      head_layer_backward(w, g, l, b, shared, dz, da);
      if (l == 0 && shared) shared_target_backward(w, g);
      if (l > 0) {
        // Through the previous layer's dropout and ReLU: its output is > 0 exactly where the
        // ReLU passed and the mask kept.
        const float* a = outputs[l - 1].data();
        const float* mask = drop ? masks[l - 1].data() : nullptr;
        const std::size_t count = std::size_t(b) * architecture.head_in(l);
#pragma omp parallel for schedule(static) num_threads(threads)
        for (std::size_t i = 0; i < count; ++i) {
          da[i] = a[i] > 0.0f ? (mask ? da[i] * mask[i] : da[i]) : 0.0f;
        }
        std::swap(dz, da);
      }
      team_clock.lap_team(stage_head_backward(l));
    }
    branches_backward(b, shared, g);
  }

  // Head layer l's weight, bias and input gradients from dz (its output's gradient): dW += dz^T x,
  // db += column sums of dz, dx = dz W (into da, or the features' gradient for layer 0; with a
  // shared target only the per-sample columns, and column_sum keeps layer 0's bias sums).
  void head_layer_backward(const Parameters& w, Gradients& g, int l, int b, bool shared,
                           const float* dz, float* da) {
    const layers::Products products = training_products();
    const int f = feature_size, in = architecture.head_in(l), out = architecture.head_out(l);
    const bool first = l == 0;
    const float* x = first ? head_input.data() : outputs[l - 1].data();
    const int ldx = first ? 2 * f : in;
    const int width = (first && shared) ? f : in;  // columns of W that saw per-sample inputs
    const float* weight = w.head_weight(l).data();
    float* dweight = g.head_weight(l).data();
    float* dbias = g.head_bias(l).data();
    float* dx = first ? head_input_gradient.data() : da;
    const int lddx = first ? 2 * f : in;
#pragma omp parallel num_threads(threads)
    {
      layers::Scratch& s = scratch[omp_get_thread_num()];
      // dW[o0:o1, :width] += dz[:, o0:o1]^T x
      const int out_w = head_block(out, threads);
#pragma omp for schedule(dynamic, 1) nowait
      for (int blk = 0; blk < block_count(out, out_w); ++blk) {
        const int o0 = blk * out_w, o1 = std::min(out, o0 + out_w);
        layers::gemm(true, false, o1 - o0, width, b, 1.0f, dz + o0, out, x, ldx, 1.0f,
                     dweight + std::size_t(o0) * in, in, s, products);
      }
      // dx[:, i0:i1] = dz W[:, i0:i1]
      const int in_w = head_block(width, threads);
#pragma omp for schedule(dynamic, 1) nowait
      for (int blk = 0; blk < block_count(width, in_w); ++blk) {
        const int i0 = blk * in_w, i1 = std::min(width, i0 + in_w);
        layers::gemm(false, false, b, i1 - i0, out, 1.0f, dz, out, weight + i0, in, 0.0f, dx + i0,
                     lddx, s, products);
      }
#pragma omp for schedule(static)
      for (int o = 0; o < out; ++o) {
        double sum = 0.0;
        for (int n = 0; n < b; ++n) sum += dz[std::size_t(n) * out + o];
        if (first) column_sum[o] = static_cast<float>(sum);
        dbias[o] += static_cast<float>(sum);
      }
    }
  }

  // The shared target's share of layer 0 is W0[:, F:2F] f_t for every sample: dW0[:, F:] +=
  // s f_t^T and d f_t = W0[:, F:]^T s, with s the batch sum of dz (column_sum).
  void shared_target_backward(const Parameters& w, Gradients& g) {
    const int f = feature_size, in = architecture.head_in(0), out = architecture.head_out(0);
    const float* weight = w.head_weight(0).data();
    float* dweight = g.head_weight(0).data();
    const float* s = column_sum.data();
#pragma omp parallel num_threads(threads)
    {
#pragma omp for schedule(static) nowait
      for (int o = 0; o < out; ++o) {
        float* row = dweight + std::size_t(o) * in + f;
        const float so = s[o];
        for (int j = 0; j < f; ++j) row[j] += so * shared_features[j];
      }
      const int f_w = head_block(f, threads);
#pragma omp for schedule(dynamic, 1)
      for (int blk = 0; blk < block_count(f, f_w); ++blk) {
        const int j0 = blk * f_w, j1 = std::min(f, j0 + f_w);
        layers::gemm(false, false, 1, j1 - j0, out, 1.0f, s, out, weight + f + j0, in, 0.0f,
                     shared_gradient.data() + j0, f, scratch[omp_get_thread_num()],
                     training_products());
      }
    }
  }

  void loss_gradient_into(float* dz, const TrainingBatch& batch) { last_loss = loss(batch, dz); }

  void branches_backward(int b, bool shared, Gradients& g) {
    const int items = b + (shared ? 1 : b);
#pragma omp parallel num_threads(threads)
    {
      detail::Profiler::Clock clock(profiler.get(), omp_get_thread_num());
      float* work = thread_work[omp_get_thread_num()].data();
      const detail::Bf16Work bf16_buffers = bf16_work(omp_get_thread_num());
      const detail::Bf16Work* bf16 =
          precision == TrainingPrecision::Bf16 ? &bf16_buffers : nullptr;
#pragma omp for schedule(dynamic, 1) nowait
      for (int lane = 0; lane < kLanes; ++lane) {
        FloatBuffer& lane_g = lane_gradients[lane];
        std::fill(lane_g.begin(), lane_g.end(), 0.0f);
        // Group j of kGroup consecutive items goes to lane j % kLanes, in increasing j.
        const int groups = (items + detail::kGroup - 1) / detail::kGroup;
        for (int group = lane; group < groups; group += kLanes) {
          const int first = group * detail::kGroup,
                    count = std::min(detail::kGroup, items - first);
          const float* d_features[detail::kGroup];
          for (int i = 0; i < count; ++i) d_features[i] = feature_gradient_of(first + i, b, shared);
          branch.backward(record_at(first), indices_at(first), count, d_features, work,
                          lane_g.data(), bf16, clock, stage_backward());
        }
      }
#pragma omp barrier
      clock.lap(stage_backward_wait());
    }
    detail::Profiler::Clock team_clock(profiler.get(), 0);
    // Lane sums in lane order, into the caller's gradients in PyTorch's layout: blocks of output
    // channels per conv, shared by the threads.
    const float* lanes[kLanes];
    for (int lane = 0; lane < kLanes; ++lane) lanes[lane] = lane_gradients[lane].data();
    constexpr int kBlock = 16;
    int blocks[kConvLayers + 1] = {0};
    for (int i = 0; i < kConvLayers; ++i) {
      blocks[i + 1] = blocks[i] + block_count(layout.conv[i].out_channels, kBlock);
    }
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int blk = 0; blk < blocks[kConvLayers]; ++blk) {
      int i = 0;
      while (blk >= blocks[i + 1]) ++i;
      const int o0 = (blk - blocks[i]) * kBlock;
      const int o1 = std::min(layout.conv[i].out_channels, o0 + kBlock);
      branch.add_lane_sums(lanes, kLanes, i, o0, o1, g.conv_weight(i).data(),
                           g.conv_bias(i).data());
    }
    team_clock.lap_team(stage_lanes());
  }

  detail::Bf16Work bf16_work(int thread) {
    if (precision != TrainingPrecision::Bf16) return {};
    return {bf16_maps[thread].data(), bf16_pairs[thread].data(), bf16_dy_pairs[thread].data()};
  }

  float* record_at(int item) {
    return record_floats.data() + branch.record_floats() * std::size_t(item);
  }
  std::int32_t* indices_at(int item) {
    return record_indices.data() + branch.record_indices() * std::size_t(item);
  }

  std::size_t bytes() const {
    std::size_t n =
        (record_floats.size() + head_input.size() + head_input_gradient.size() + gradient_a.size() +
         gradient_b.size() + labels.size() + shared_features.size() + shared_gradient.size() +
         target_half.size() + column_sum.size()) *
            sizeof(float) +
        record_indices.size() * sizeof(std::int32_t);
    for (const auto& v : outputs) n += v.size() * sizeof(float);
    for (const auto& v : masks) n += v.size() * sizeof(float);
    for (const auto& lane : lane_gradients) n += lane.size() * sizeof(float);
    for (const auto& work : thread_work) n += work.size() * sizeof(float);
    for (const auto& v : bf16_maps) n += v.size() * sizeof(std::uint16_t);
    for (const auto& v : bf16_pairs) n += v.size() * sizeof(std::uint32_t);
    for (const auto& v : bf16_dy_pairs) n += v.size() * sizeof(std::uint32_t);
    for (const auto& s : scratch) n += s.bytes();
    return n;
  }

  Architecture architecture;
  InputNormalization normalization;
  detail::BranchLayout layout;
  detail::TrainingBranch branch;  // the kernels chosen when the session was built
  int threads = 1;
  TrainingPrecision precision = TrainingPrecision::F32;
  int feature_size = 0;
  int head_layers = 0;
  double last_loss = 0.0;

  int item_capacity = 0, batch_capacity = 0;
  FloatBuffer record_floats;
  std::vector<std::int32_t> record_indices;
  FloatBuffer head_input;                        // [B, 2F]: rows [f_current | f_target]
  FloatBuffer head_input_gradient;               // [B, 2F]
  FloatBuffer shared_features, shared_gradient;  // the shared target's features and gradient
  FloatBuffer target_half, column_sum;           // [out0]
  std::vector<FloatBuffer> outputs;              // [B, out_l], hidden ones after ReLU and dropout
  std::vector<FloatBuffer> masks;                // [B, out_l] dropout multipliers (hidden layers)
  FloatBuffer gradient_a, gradient_b;
  FloatBuffer labels;
  std::vector<layers::Scratch> scratch;  // per thread, the head's GEMMs
  std::vector<FloatBuffer> thread_work;  // per thread, the branch's backward maps
  // Per thread with bf16 products: the branch's bf16 copies (detail::Bf16Work).
  std::vector<std::vector<std::uint16_t, AlignedAllocator<std::uint16_t>>> bf16_maps;
  std::vector<std::vector<std::uint32_t, AlignedAllocator<std::uint32_t>>> bf16_pairs,
      bf16_dy_pairs;
  std::vector<FloatBuffer> lane_gradients;  // per lane: conv weight (dW^T) and bias gradients
  std::unique_ptr<detail::Profiler> profiler;  // with TrainingOptions::profile
};

TrainingSession::TrainingSession(const Architecture& architecture,
                                 const InputNormalization& normalization,
                                 const TrainingOptions& options)
    : impl_(std::make_unique<Impl>(architecture, normalization, options)) {}
TrainingSession::~TrainingSession() = default;
TrainingSession::TrainingSession(TrainingSession&&) noexcept = default;
TrainingSession& TrainingSession::operator=(TrainingSession&&) noexcept = default;

double TrainingSession::forward_backward(const Parameters& weights, const TrainingBatch& batch,
                                         Gradients& gradients, std::uint64_t dropout_seed) {
  impl_->check_weights(weights);
  impl_->check_weights(gradients);
  const bool shared = impl_->check_batch(batch, /*need_labels=*/true);
  if (impl_->profiler) impl_->profiler->begin_call();
  impl_->forward(weights, batch, shared, /*train=*/true, dropout_seed);
  impl_->backward(weights, batch, shared, gradients);
  if (impl_->profiler) {
    impl_->count_flops(static_cast<int>(batch.current.size()), shared);
    impl_->profiler->end_call();
  }
  return impl_->last_loss;
}

double TrainingSession::evaluate(const Parameters& weights, const TrainingBatch& batch,
                                 std::span<std::array<float, 4>> outputs,
                                 std::span<float> yaw_outputs) {
  impl_->check_weights(weights);
  const bool shared = impl_->check_batch(batch, /*need_labels=*/false);
  if (!outputs.empty() && outputs.size() != batch.current.size()) {
    throw ConfigError("training session: evaluate() got " + std::to_string(outputs.size()) +
                      " output slots for " + std::to_string(batch.current.size()) + " pairs");
  }
  const int width = impl_->architecture.outputs();
  if (!yaw_outputs.empty() &&
      (!impl_->architecture.yaw_output || yaw_outputs.size() != batch.current.size())) {
    throw ConfigError("training session: evaluate() got " + std::to_string(yaw_outputs.size()) +
                      " yaw output slots for " + std::to_string(batch.current.size()) +
                      " pairs" + (impl_->architecture.yaw_output ? "" : " of a network without yaw"));
  }
  impl_->forward(weights, batch, shared, /*train=*/false, 0);
  const float* y = impl_->outputs.back().data();
  for (std::size_t n = 0; n < outputs.size(); ++n) {
    for (int k = 0; k < kOutputs; ++k) outputs[n][k] = y[n * width + k];
  }
  for (std::size_t n = 0; n < yaw_outputs.size(); ++n) yaw_outputs[n] = y[n * width + kYawOutput];
  return batch.labels.empty() ? 0.0 : impl_->loss(batch, nullptr);
}

SessionProfile TrainingSession::profile() const {
  return impl_->profiler ? impl_->profiler->report() : SessionProfile{};
}

void TrainingSession::reset_profile() {
  if (impl_->profiler) impl_->profiler->reset();
}

const Architecture& TrainingSession::architecture() const { return impl_->architecture; }
int TrainingSession::threads() const { return impl_->threads; }
TrainingPrecision TrainingSession::precision() const { return impl_->precision; }
std::size_t TrainingSession::workspace_bytes() const { return impl_->bytes(); }

}  // namespace seegrasp::nn
