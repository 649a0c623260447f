// Layer-level kernels of the network at the paper preset's shapes (224x224 RGB, full width), one
// thread: where a tick's and a training step's time goes. The end-to-end figures are
// `seegrasp bench`'s.
//   build/nn_benchmark --benchmark_filter=Conv
#include <benchmark/benchmark.h>

#include <vector>

#include "seegrasp/core/rng.hpp"
#include "seegrasp/nn/half.hpp"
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

void BM_ConvForward(benchmark::State& state) {
  const auto& s = kConv[state.range(0)];
  const auto x = random(s.input_size(), 1), w = random(s.weight_size(), 2),
             b = random(s.out_channels, 3);
  std::vector<float> y(s.output_size());
  layers::Scratch scratch;
  for (auto _ : state) {
    layers::conv2d_forward(s, x.data(), w.data(), b.data(), y.data(), scratch, true);
    benchmark::DoNotOptimize(y.data());
  }
  set_flops(state, 2.0 * double(s.weight_size()) * s.positions());
}
BENCHMARK(BM_ConvForward)->DenseRange(0, 4)->Unit(benchmark::kMillisecond);

void BM_ConvBackward(benchmark::State& state) {
  const auto& s = kConv[state.range(0)];
  const auto x = random(s.input_size(), 1), w = random(s.weight_size(), 2),
             dy = random(s.output_size(), 3);
  std::vector<float> dw(s.weight_size()), db(s.out_channels), dx(s.input_size());
  layers::Scratch scratch;
  const bool first = state.range(0) == 0;  // the image needs no gradient
  for (auto _ : state) {
    layers::conv2d_backward(s, x.data(), w.data(), dy.data(), dw.data(), db.data(),
                            first ? nullptr : dx.data(), scratch);
    benchmark::DoNotOptimize(dw.data());
  }
  set_flops(state, (first ? 2.0 : 4.0) * double(s.weight_size()) * s.positions());
}
BENCHMARK(BM_ConvBackward)->DenseRange(0, 4)->Unit(benchmark::kMillisecond);

void BM_Im2col(benchmark::State& state) {
  const auto& s = kConv[state.range(0)];
  const auto x = random(s.input_size(), 1);
  std::vector<float> col(std::size_t(s.patch_size()) * s.positions());
  for (auto _ : state) {
    layers::im2col(s, x.data(), col.data(), 0, s.positions());
    benchmark::DoNotOptimize(col.data());
  }
  state.SetBytesProcessed(std::int64_t(state.iterations()) * col.size() * sizeof(float));
}
BENCHMARK(BM_Im2col)->DenseRange(0, 4)->Unit(benchmark::kMicrosecond);

void BM_MaxPool(benchmark::State& state) {
  const layers::PoolShape s{64, 55, 55};
  const auto x = random(s.input_size(), 1);
  std::vector<float> y(s.output_size());
  std::vector<std::int32_t> arg(s.output_size());
  for (auto _ : state) {
    layers::maxpool_forward(s, x.data(), y.data(), arg.data());
    benchmark::DoNotOptimize(y.data());
  }
}
BENCHMARK(BM_MaxPool)->Unit(benchmark::kMicrosecond);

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
