#include "branch_plan.hpp"

#include <algorithm>
#include <cstring>
#include <numeric>

#include "seegrasp/core/error.hpp"

namespace seegrasp::nn::detail {
namespace {

int round_up(int a, int b) { return (a + b - 1) / b * b; }

// Multiply-adds of the direct method (positions and channels padded to whole register tiles).
double direct_cost(const layers::ConvShape& s, const KernelTable& k) {
  return double(round_up(s.positions(), k.conv_rows)) * s.patch_size() *
         round_up(s.out_channels, k.lanes);
}

int tiles_of(const layers::ConvShape& s, int m) {
  return ((s.in_height + m - 1) / m) * ((s.in_width + m - 1) / m);
}

// Multiply-adds of Winograd F(m x m, r x r): the products plus both transforms.
double winograd_cost(const layers::ConvShape& s, int m, const KernelTable& k) {
  const int r = s.kernel, a = m + r - 1, tiles = tiles_of(s, m);
  const double products = double(a) * a * round_up(tiles, k.wino_rows) * s.in_channels *
                          round_up(s.out_channels, k.lanes);
  const double input = 2.0 * a * a * a * s.in_channels * tiles;
  const double output = double(m * a * a + m * m * a) * tiles * s.out_channels;
  return products + input + output;
}

bool winograd_applies(const layers::ConvShape& s) {
  return (s.kernel == 3 || s.kernel == 5) && s.stride == 1 && s.padding == (s.kernel - 1) / 2;
}

// The Winograd tile size that beats the direct method clearly (the direct GEMM runs closer to
// the machine's peak than Winograd's products and transforms), or 0.
int choose_winograd(const layers::ConvShape& s, const KernelTable& k) {
  if (!winograd_applies(s)) return 0;
  int best_m = 0;
  double best = 0.8 * direct_cost(s, k);
  for (int m : s.kernel == 3 ? std::vector<int>{2, 4} : std::vector<int>{2, 3}) {
    const double cost = winograd_cost(s, m, k);
    if (cost < best) {
      best = cost;
      best_m = m;
    }
  }
  return best_m;
}

void plan_direct(ConvPlan& p, const float* weight, const KernelTable& k) {
  const layers::ConvShape& s = p.shape;
  const int row = p.input.row_floats(), c = s.in_channels, kk = s.kernel;
  p.k_offset.resize(s.patch_size());
  for (int ky = 0; ky < kk; ++ky) {
    for (int kx = 0; kx < kk; ++kx) {
      for (int ci = 0; ci < c; ++ci) p.k_offset[(ky * kk + kx) * c + ci] = ky * row + kx * c + ci;
    }
  }
  p.p_in.resize(s.positions());
  p.p_out.resize(s.positions());
  for (int oy = 0; oy < s.out_height(); ++oy) {
    for (int ox = 0; ox < s.out_width(); ++ox) {
      const int q = oy * s.out_width() + ox;
      p.p_in[q] = oy * s.stride * row + ox * s.stride * c;
      p.p_out[q] = oy * p.output.row_floats() + ox * s.out_channels;
    }
  }
  p.packed = FloatBuffer(k.conv_weights_floats(s.out_channels, s.patch_size()));
  k.conv_pack_weights(s.out_channels, s.in_channels, s.kernel, weight, p.packed.data());
}

void plan_winograd(ConvPlan& p, int m, const float* weight, const KernelTable& k) {
  const layers::ConvShape& s = p.shape;
  p.matrices = winograd_matrices(m, s.kernel);
  WinogradGeometry& g = p.geometry;
  g.m = m;
  g.r = s.kernel;
  g.alpha = p.matrices.alpha;
  g.bt = p.matrices.bt.data();
  g.g = p.matrices.g.data();
  g.at = p.matrices.at.data();
  g.in_channels = s.in_channels;
  g.out_channels = s.out_channels;
  g.height = s.in_height;
  g.width = s.in_width;
  g.lanes = k.lanes;
  g.tiles_y = (s.in_height + m - 1) / m;
  g.tiles_x = (s.in_width + m - 1) / m;
  g.tiles = g.tiles_y * g.tiles_x;
  g.tile_stride = round_up(g.tiles, k.wino_rows);
  g.in_row = p.input.row_floats();
  g.out_row = p.output.row_floats();
  p.u = FloatBuffer(k.winograd_weights_floats(g));
  k.winograd_pack_weights(g, weight, p.u.data());
  const std::size_t a2 = std::size_t(g.alpha) * g.alpha;
  p.v_floats = a2 * g.tile_stride * g.in_channels;
  p.m_floats = a2 * g.tile_stride * g.out_channels_padded();
}

}  // namespace

BranchPlan::BranchPlan(const BranchLayout& layout, const Parameters& weights,
                       const KernelTable& kernels, const BranchPlanOptions& options)
    : layout_(&layout), weights_(&weights), kernels_(&kernels) {
  input_size_ = layout.conv[0].in_height;
  int winograd_m[kConvLayers] = {};
  // Input maps: zero-padded by the layer's padding, and for Winograd to whole tiles.
  for (int i = 0; i < kConvLayers; ++i) {
    ConvPlan& p = conv_[i];
    p.shape = layout.conv[i];
    const layers::ConvShape& s = p.shape;
    winograd_m[i] = options.winograd ? choose_winograd(s, kernels) : 0;
    p.method = winograd_m[i] > 0 ? ConvMethod::Winograd : ConvMethod::Direct;
    int rows = s.in_height + 2 * s.padding, cols = s.in_width + 2 * s.padding;
    if (winograd_m[i] > 0) {
      const int m = winograd_m[i];
      rows = std::max(rows, (s.in_height + m - 1) / m * m + s.kernel - 1);
      cols = std::max(cols, (s.in_width + m - 1) / m * m + s.kernel - 1);
    }
    p.input = HwcMap{arena_floats_, rows, cols, s.in_channels, s.padding};
    arena_floats_ += p.input.floats();
  }
  // Outputs: a pool's unpadded input after conv 1, 2 and 5 (torchvision's pools), else the next
  // layer's input.
  for (int i = 0; i < kConvLayers; ++i) {
    ConvPlan& p = conv_[i];
    const layers::ConvShape& s = p.shape;
    if (i == 0 || i == 1 || i == 4) {
      p.output = HwcMap{arena_floats_, s.out_height(), s.out_width(), s.out_channels, 0};
      arena_floats_ += p.output.floats();
    } else {
      p.output = conv_[i + 1].input;
    }
  }
  const layers::PoolShape& last = layout.pool[2];
  pool_out3_ = HwcMap{arena_floats_, last.out_height(), last.out_width(), last.channels, 0};
  arena_floats_ += pool_out3_.floats();
  for (int i = 0; i < kConvLayers; ++i) {
    ConvPlan& p = conv_[i];
    const float* w = weights.conv_weight(i).data();
    if (p.method == ConvMethod::Winograd) {
      plan_winograd(p, winograd_m[i], w, kernels);
      shared_floats_ = std::max(shared_floats_, p.v_floats + p.m_floats);
    } else {
      plan_direct(p, w, kernels);
    }
  }
}

void BranchPlan::load(const ImageView& image, PixelFormat format,
                      const InputNormalization& normalization, float* arena,
                      std::string_view what) const {
  load_image_hwc(image, input_size_, format, normalization, conv_[0].input, arena, what);
}

std::vector<std::string> BranchPlan::stage_names() {
  std::vector<std::string> names;
  for (int i = 1; i <= kConvLayers; ++i) {
    for (const char* part : {" input", " multiply", " output", " wait"}) {
      names.push_back("conv" + std::to_string(i) + part);
    }
  }
  for (int j = 1; j <= 3; ++j) {
    names.push_back("pool" + std::to_string(j));
    names.push_back("pool" + std::to_string(j) + " wait");
  }
  return names;
}

void BranchPlan::forward(float* arena, float* shared, float* features, int thread, int threads,
                         Profiler::Clock& clock) const {
  const KernelTable& k = *kernels_;
  const auto lanes_split = [&](int n) {
    const Range r = split((n + k.lanes - 1) / k.lanes, threads, thread);
    return Range{r.begin * k.lanes, std::min(n, r.end * k.lanes)};
  };
  int pool_index = 0;
  for (int i = 0; i < kConvLayers; ++i) {
    const ConvPlan& p = conv_[i];
    const layers::ConvShape& s = p.shape;
    const float* x = arena + p.input.offset;
    float* y = arena + p.output.origin();
    const float* bias = weights_->conv_bias(i).data();
    const int stage = 4 * i;  // input, multiply, output, wait
    if (p.method == ConvMethod::Direct) {
      // Split positions (whole register tiles) where there are enough, else output channels:
      // small maps give too few rows to share.
      const int panels = (s.positions() + k.conv_rows - 1) / k.conv_rows;
      if (panels >= 4 * threads) {
        const Range q = split(panels, threads, thread);
        k.conv_direct(p.direct(), p.packed.data(), bias, x, y, q.begin * k.conv_rows,
                      std::min(s.positions(), q.end * k.conv_rows), 0, s.out_channels, true);
      } else {
        const Range o = lanes_split(s.out_channels);
        if (o.begin < o.end) {
          k.conv_direct(p.direct(), p.packed.data(), bias, x, y, 0, s.positions(), o.begin, o.end,
                        true);
        }
      }
      clock.lap(stage + 1);
    } else {
      const WinogradGeometry& g = p.geometry;
      float* v = shared;
      float* m = shared + p.v_floats;
      const Range t = split(g.tile_stride, threads, thread);
      k.winograd_input(g, x, t.begin, t.end, v);
      clock.lap(stage);
#pragma omp barrier
      clock.lap(stage + 3);
      // Each thread multiplies and transforms its own output channels (whole panels of U).
      const Range panels = split((s.out_channels + k.wino_cols - 1) / k.wino_cols, threads, thread);
      const Range o{panels.begin * k.wino_cols, std::min(s.out_channels, panels.end * k.wino_cols)};
      if (o.begin < o.end) {
        k.winograd_multiply(g, v, p.u.data(), m, o.begin, o.end);
        clock.lap(stage + 1);
        k.winograd_output(g, m, bias, y, o.begin, o.end, /*relu=*/true);
        clock.lap(stage + 2);
      }
    }
#pragma omp barrier
    clock.lap(stage + 3);
    if (i == 0 || i == 1 || i == 4) {
      const layers::PoolShape& ps = layout_->pool[pool_index];
      const HwcMap& dest = pool_index < 2 ? conv_[i + 1].input : pool_out3_;
      const PoolHwc pool{ps.channels,     ps.kernel,
                         ps.stride,       ps.out_height(),
                         ps.out_width(),  p.output.row_floats(),
                         dest.row_floats()};
      const Range c = lanes_split(ps.channels);
      if (c.begin < c.end) {
        k.maxpool_hwc(pool, y, arena + dest.origin(), c.begin, c.end);
      }
      if (pool_index == 2) {
        // Same channels, same thread: no barrier between the two pools.
        adaptive_average_hwc(layout_->average, arena + dest.origin(), dest.row_floats(), features,
                             c.begin, c.end);
      }
      const int pool_stage = 4 * kConvLayers + 2 * pool_index;
      clock.lap(pool_stage);
#pragma omp barrier
      clock.lap(pool_stage + 1);
      ++pool_index;
    }
  }
}

}  // namespace seegrasp::nn::detail
