// Layer-level kernels of the network at the paper preset's shapes (224x224 RGB, full width), one
// thread: where a tick's and a training step's time goes. The end-to-end figures are
// `seegrasp bench`'s.
//   build/nn_benchmark --benchmark_filter=TrainingConv
#include <benchmark/benchmark.h>

#include <vector>

#include "seegrasp/core/rng.hpp"
#include "seegrasp/nn/half.hpp"
#include "kernel_table.hpp"
#include "layers.hpp"
#include "seegrasp/nn/kernels.hpp"

namespace seegrasp::nn {
namespace {

std::vector<float> random(std::size_t n, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<float> v(n);
  for (auto& x : v) x = static_cast<float>(rng.uniform(-1, 1));
  return v;
}

// The branch's convolutions at 224x224: {in_channels, side, out_channels, kernel, stride, pad}.
const layers::ConvShape kConv[] = {
    {3, 224, 224, 64, 11, 4, 2}, {64, 27, 27, 192, 5, 1, 2},  {192, 13, 13, 384, 3, 1, 1},
    {384, 13, 13, 256, 3, 1, 1}, {256, 13, 13, 256, 3, 1, 1},
};

// flops per iteration -> a GFLOP/s counter.
void set_flops(benchmark::State& state, double flops) {
  state.counters["GFLOP/s"] =
      benchmark::Counter(flops * double(state.iterations()) / 1e9, benchmark::Counter::kIsRate);
}

// The training branch's convolutions at the paper preset's shapes, one image, channels last:
// the forward (conv_direct, bias and ReLU fused) and the weight gradient, float32 (argument 1:
// 0) or bf16 (1; AVX-512 BF16 only). Operations counted as direct convolutions.
struct HwcConv {
  layers::ConvShape s;
  int rows, cols, row;
  std::vector<float> x, dy, bias;
  std::vector<std::int32_t> k_offset, p_in, p_out, pair_offset;
  explicit HwcConv(const layers::ConvShape& shape)
      : s(shape),
        rows(s.in_height + 2 * s.padding),
        cols(s.in_width + 2 * s.padding),
        row(cols * s.in_channels),
        x(random(std::size_t(rows) * row + 16, 1)),
        dy(random(s.output_size(), 2)),
        bias(random(s.out_channels + 16, 3)) {
    for (int ky = 0; ky < s.kernel; ++ky) {
      for (int kx = 0; kx < s.kernel; ++kx) {
        for (int c = 0; c < s.in_channels; ++c) k_offset.push_back(ky * row + kx * s.in_channels + c);
      }
      for (int t = 0; t < (s.kernel * s.in_channels + 1) / 2; ++t) pair_offset.push_back(ky * row + 2 * t);
    }
    for (int p = 0; p < s.positions(); ++p) {
      p_in.push_back((p / s.out_width()) * s.stride * row + (p % s.out_width()) * s.stride * s.in_channels);
      p_out.push_back(p * s.out_channels);
    }
  }
};

void BM_TrainingConvForward(benchmark::State& state) {
  const detail::KernelTable& k = detail::active_kernels();
  const bool bf16 = state.range(1) == 1;
  if (bf16 && k.conv_direct_bf16 == nullptr) return state.SkipWithError("no AVX-512 BF16");
  HwcConv c(kConv[state.range(0)]);
  const auto w = random(c.s.weight_size(), 4);
  std::vector<float> y(c.s.output_size());
  if (bf16) {
    std::vector<std::uint32_t> packed(k.conv_bf16_weights_words(c.s.out_channels, c.s.in_channels, c.s.kernel));
    k.conv_pack_weights_bf16(c.s.out_channels, c.s.in_channels, c.s.kernel, w.data(), packed.data());
    std::vector<std::uint16_t> xb(c.x.size());
    const detail::DirectConvBf16 d{int(c.pair_offset.size()), c.s.positions(), c.s.out_channels,
                                   c.pair_offset.data(), c.p_in.data(), c.p_out.data()};
    for (auto _ : state) {
      k.to_bf16(c.x.data(), xb.data(), c.x.size());  // as training converts each input map
      k.conv_direct_bf16(d, packed.data(), c.bias.data(), xb.data(), y.data(), 0, d.positions, 0,
                         c.s.out_channels, true);
      benchmark::DoNotOptimize(y.data());
    }
  } else {
    std::vector<float> packed(k.conv_weights_floats(c.s.out_channels, c.s.patch_size()));
    k.conv_pack_weights(c.s.out_channels, c.s.in_channels, c.s.kernel, w.data(), packed.data());
    const detail::DirectConv d{c.s.patch_size(), c.s.positions(), c.s.out_channels,
                               c.k_offset.data(), c.p_in.data(), c.p_out.data()};
    for (auto _ : state) {
      k.conv_direct(d, packed.data(), c.bias.data(), c.x.data(), y.data(), 0, d.positions, 0,
                    c.s.out_channels, true);
      benchmark::DoNotOptimize(y.data());
    }
  }
  set_flops(state, 2.0 * double(c.s.weight_size()) * c.s.positions());
}
BENCHMARK(BM_TrainingConvForward)->ArgsProduct({{0, 1, 2, 3, 4}, {0, 1}})->Unit(benchmark::kMillisecond);

void BM_TrainingConvWeightGradient(benchmark::State& state) {
  const detail::KernelTable& k = detail::active_kernels();
  const bool bf16 = state.range(1) == 1;
  if (bf16 && k.conv_weight_gradient_bf16 == nullptr) return state.SkipWithError("no AVX-512 BF16");
  HwcConv c(kConv[state.range(0)]);
  const int cout = c.s.out_channels, ow = c.s.out_width(), half = (ow + 1) / 2;
  std::vector<float> dw(std::size_t(c.s.patch_size()) * cout);
  std::vector<std::int32_t> p_dy(c.s.positions()), pair_in, pair_dy;
  for (int p = 0; p < c.s.positions(); ++p) p_dy[p] = p * cout;
  for (int oy = 0; oy < c.s.out_height(); ++oy) {
    for (int j = 0; j < half; ++j) {
      pair_in.push_back(c.p_in[oy * ow + 2 * j]);
      pair_dy.push_back(int(pair_dy.size()) * cout);
    }
  }
  std::vector<std::uint32_t> xp(c.x.size()), dyp(pair_dy.size() * cout);
  for (auto _ : state) {
    if (bf16) {
      // As training does per image: the pair map and the interleaved dy, then the products.
      k.pair_bf16(c.x.data(), c.x.size(), c.s.stride * c.s.in_channels, xp.data());
      for (std::size_t j = 0; j < pair_dy.size(); ++j) {
        const int q = int(j / half) * ow + 2 * int(j % half);
        k.interleave_bf16(c.dy.data() + q * cout, 2 * int(j % half) + 1 < ow ? c.dy.data() + (q + 1) * cout : nullptr,
                          cout, dyp.data() + pair_dy[j]);
      }
      const detail::WeightGradientBf16 d{c.s.patch_size(), int(pair_in.size()), cout,
                                         c.k_offset.data(), pair_in.data(), pair_dy.data()};
      k.conv_weight_gradient_bf16(d, xp.data(), dyp.data(), dw.data(), cout, 0, c.s.patch_size());
    } else {
      const detail::WeightGradient d{c.s.patch_size(), c.s.positions(), cout, c.k_offset.data(),
                                     c.p_in.data(), p_dy.data()};
      k.conv_weight_gradient(d, c.x.data(), c.dy.data(), dw.data(), cout, 0, c.s.patch_size());
    }
    benchmark::DoNotOptimize(dw.data());
  }
  set_flops(state, 2.0 * double(c.s.weight_size()) * c.s.positions());
}
BENCHMARK(BM_TrainingConvWeightGradient)->ArgsProduct({{0, 1, 2, 3, 4}, {0, 1}})->Unit(benchmark::kMillisecond);

void BM_MaxPoolArgmax(benchmark::State& state) {
  const detail::KernelTable& k = detail::active_kernels();
  const int c = 64, side = 55, out = 27;
  const auto x = random(std::size_t(side) * side * c, 1);
  std::vector<float> y(std::size_t(out) * out * c);
  std::vector<std::int32_t> arg(y.size());
  const detail::PoolHwc p{c, 3, 2, out, out, side * c, out * c};
  for (auto _ : state) {
    k.maxpool_hwc_argmax(p, side, x.data(), y.data(), arg.data());
    benchmark::DoNotOptimize(y.data());
  }
}
BENCHMARK(BM_MaxPoolArgmax)->Unit(benchmark::kMicrosecond);

// The head's first layer at batch 1: the current half of 4096 x 18432 (what a tick reads).
void BM_GemvHead0(benchmark::State& state) {
  const int rows = 4096, cols = 9216, ld = 18432;
  const auto w = random(std::size_t(rows) * ld, 1), x = random(cols, 2);
  std::vector<float> y(rows);
  for (auto _ : state) {
    layers::gemv(rows, cols, w.data(), ld, x.data(), y.data(), false);
    benchmark::DoNotOptimize(y.data());
  }
  state.SetBytesProcessed(std::int64_t(state.iterations()) * rows * cols * sizeof(float));
}
BENCHMARK(BM_GemvHead0)->Unit(benchmark::kMillisecond);

void BM_GemvHead0Bf16(benchmark::State& state) {
  const int rows = 4096, cols = 9216;
  const auto wf = random(std::size_t(rows) * cols, 1), x = random(cols, 2);
  std::vector<std::uint16_t> w(wf.size());
  for (std::size_t i = 0; i < w.size(); ++i) w[i] = f32_to_bf16(wf[i]);
  std::vector<float> y(rows);
  for (auto _ : state) {
    layers::gemv_bf16(rows, cols, w.data(), cols, x.data(), y.data(), false);
    benchmark::DoNotOptimize(y.data());
  }
  state.SetBytesProcessed(std::int64_t(state.iterations()) * rows * cols * sizeof(std::uint16_t));
}
BENCHMARK(BM_GemvHead0Bf16)->Unit(benchmark::kMillisecond);

// Training's head GEMMs at batch 256: forward block (256 x 128 x 9216), weight gradient and
// input gradient blocks; argument 0 float32 products, 1 bf16 (AVX-512 BF16 only).
layers::Products products(benchmark::State& state) {
  return state.range(0) == 1 ? layers::Products::Bf16 : layers::Products::F32;
}
bool skip_bf16(benchmark::State& state) {
  if (products(state) == layers::Products::Bf16 && !bf16_products_available()) {
    state.SkipWithError("no AVX-512 BF16 on this CPU");
    return true;
  }
  return false;
}

void time_gemm(benchmark::State& state, bool ta, bool tb, int m, int n, int k) {
  if (skip_bf16(state)) return;
  const auto a = random(std::size_t(m) * k, 1), b = random(std::size_t(n) * k, 2);
  std::vector<float> c(std::size_t(m) * n);
  layers::Scratch scratch;
  for (auto _ : state) {
    layers::gemm(ta, tb, m, n, k, 1.0f, a.data(), ta ? m : k, b.data(), tb ? k : n, 1.0f,
                 c.data(), n, scratch, products(state));
    benchmark::DoNotOptimize(c.data());
  }
  set_flops(state, 2.0 * m * n * k);
}
void BM_GemmHeadForwardBlock(benchmark::State& state) {
  time_gemm(state, false, true, 256, 128, 9216);
}
BENCHMARK(BM_GemmHeadForwardBlock)->DenseRange(0, 1)->Unit(benchmark::kMillisecond);
void BM_GemmHeadWeightGradientBlock(benchmark::State& state) {
  time_gemm(state, true, false, 128, 9216, 256);
}
BENCHMARK(BM_GemmHeadWeightGradientBlock)->DenseRange(0, 1)->Unit(benchmark::kMillisecond);
void BM_GemmHeadInputGradientBlock(benchmark::State& state) {
  time_gemm(state, false, false, 256, 1152, 4096);
}
BENCHMARK(BM_GemmHeadInputGradientBlock)->DenseRange(0, 1)->Unit(benchmark::kMillisecond);
// A square product whose operands stay in cache: what the register tile gives.
void BM_GemmSquare(benchmark::State& state) { time_gemm(state, false, false, 512, 480, 512); }
BENCHMARK(BM_GemmSquare)->DenseRange(0, 1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace seegrasp::nn

BENCHMARK_MAIN();
