// GEMM on Eigen's blocked kernel, called below its expression layer so that the packing buffers
// come from our Scratch: Eigen's own product allocates them on every call above 128 KB, which
// would break the allocation-free tick. Measured against OpenBLAS 0.3.21 on this machine's
// AVX-512 core the two are within a few percent for our shapes (docs/network.md), so the
// library needs no BLAS.
#define EIGEN_DONT_PARALLELIZE
#include <Eigen/Core>
#include <algorithm>
#include <cstring>

#include "seegrasp/nn/layers.hpp"

namespace seegrasp::nn::layers {
namespace {

using Index = Eigen::Index;

// Blocking sizes as Eigen would choose them, with buffers we own.
class ScratchBlocking : public Eigen::internal::level3_blocking<float, float> {
 public:
  ScratchBlocking(Index rows, Index cols, Index depth) {
    this->m_mc = rows;
    this->m_nc = cols;
    this->m_kc = depth;
    Eigen::internal::computeProductBlockingSizes<float, float, 1, Index>(this->m_kc, this->m_mc,
                                                                         this->m_nc, Index{1});
  }
  std::size_t size_a() const { return round_up(std::size_t(this->m_kc) * this->m_mc); }
  std::size_t size_b() const { return round_up(std::size_t(this->m_kc) * this->m_nc); }
  void use(Scratch& scratch) {
    float* buffer = scratch.packing(size_a() + size_b());
    this->m_blockA = buffer;
    this->m_blockB = buffer + size_a();
  }

 private:
  static std::size_t round_up(std::size_t n) { return (n + 15) / 16 * 16; }
};

template <int LhsOrder, int RhsOrder>
void run_colmajor(Index rows, Index cols, Index depth, const float* lhs, Index lhs_stride,
                  const float* rhs, Index rhs_stride, float* res, Index res_stride, float alpha,
                  Scratch& scratch) {
  ScratchBlocking blocking(rows, cols, depth);
  blocking.use(scratch);
  Eigen::internal::general_matrix_matrix_product<Index, float, LhsOrder, false, float, RhsOrder,
                                                 false, Eigen::ColMajor, 1>::run(rows, cols, depth,
                                                                                 lhs, lhs_stride,
                                                                                 rhs, rhs_stride,
                                                                                 res, 1, res_stride,
                                                                                 alpha, blocking,
                                                                                 nullptr);
}

}  // namespace

std::size_t gemm_packing_floats(int m, int n, int k) {
  if (m <= 0 || n <= 0 || k <= 0) return 0;
  const ScratchBlocking blocking(n, m, k);  // the column-major problem gemm() hands to Eigen
  return blocking.size_a() + blocking.size_b();
}

void gemm(bool trans_a, bool trans_b, int m, int n, int k, float alpha, const float* a, int lda,
          const float* b, int ldb, float beta, float* c, int ldc, Scratch& scratch) {
  if (m <= 0 || n <= 0) return;
  if (beta == 0.0f) {
    for (int i = 0; i < m; ++i) std::memset(c + std::size_t(i) * ldc, 0, sizeof(float) * n);
  } else if (beta != 1.0f) {
    for (int i = 0; i < m; ++i) {
      float* row = c + std::size_t(i) * ldc;
      for (int j = 0; j < n; ++j) row[j] *= beta;
    }
  }
  if (k <= 0 || alpha == 0.0f) return;
  // Row-major C = op(A) op(B) is column-major C^T = op(B)^T op(A)^T: Eigen's lhs is op(B)^T
  // (n x k), its rhs op(A)^T (k x m). A row-major matrix read as column-major is its transpose,
  // so a non-transposed operand becomes a ColMajor one and a transposed operand a RowMajor one.
  constexpr int kCol = Eigen::ColMajor;
  constexpr int kRow = Eigen::RowMajor;
  if (!trans_b && !trans_a) {
    run_colmajor<kCol, kCol>(n, m, k, b, ldb, a, lda, c, ldc, alpha, scratch);
  } else if (!trans_b && trans_a) {
    run_colmajor<kCol, kRow>(n, m, k, b, ldb, a, lda, c, ldc, alpha, scratch);
  } else if (trans_b && !trans_a) {
    run_colmajor<kRow, kCol>(n, m, k, b, ldb, a, lda, c, ldc, alpha, scratch);
  } else {
    run_colmajor<kRow, kRow>(n, m, k, b, ldb, a, lda, c, ldc, alpha, scratch);
  }
}

}  // namespace seegrasp::nn::layers
