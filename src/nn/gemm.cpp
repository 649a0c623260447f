// GEMM on the run-time chosen kernel copy (kernel_table.hpp): blocked, packed, with the packing
// buffers from the caller's Scratch so that a hot loop allocates nothing.
#include "kernel_table.hpp"
#include "seegrasp/nn/layers.hpp"

namespace seegrasp::nn::layers {

std::size_t gemm_packing_floats(int m, int n, int k) {
  return detail::active_kernels().gemm_workspace(m, n, k);
}

void gemm(bool trans_a, bool trans_b, int m, int n, int k, float alpha, const float* a, int lda,
          const float* b, int ldb, float beta, float* c, int ldc, Scratch& scratch) {
  const detail::KernelTable& kernels = detail::active_kernels();
  float* workspace = scratch.packing(kernels.gemm_workspace(m, n, k));
  kernels.gemm(trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc, workspace);
}

}  // namespace seegrasp::nn::layers
