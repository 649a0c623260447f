// GEMM on the run-time chosen kernel copy (kernel_table.hpp): blocked, packed, with the packing
// buffers from the caller's Scratch so that a hot loop allocates nothing.
#include "kernel_table.hpp"
#include "layers.hpp"

namespace seegrasp::nn::layers {

std::size_t gemm_packing_floats(int m, int n, int k, Products products) {
  const detail::KernelTable& kernels = detail::active_kernels();
  return products == Products::Bf16 ? kernels.gemm_bf16_workspace(m, n, k)
                                    : kernels.gemm_workspace(m, n, k);
}

void gemm(bool trans_a, bool trans_b, int m, int n, int k, float alpha, const float* a, int lda,
          const float* b, int ldb, float beta, float* c, int ldc, Scratch& scratch,
          Products products) {
  const detail::KernelTable& kernels = detail::active_kernels();
  if (products == Products::Bf16) {
    float* workspace = scratch.packing(kernels.gemm_bf16_workspace(m, n, k));
    kernels.gemm_bf16(trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc, workspace);
    return;
  }
  float* workspace = scratch.packing(kernels.gemm_workspace(m, n, k));
  kernels.gemm(trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc, workspace);
}

}  // namespace seegrasp::nn::layers
