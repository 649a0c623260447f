// The general GEMM: operands packed into panels, then register tiles.
// A part of kernels_impl.hpp (see there), which includes it once per instruction set after the
// vector vocabulary (simd_*.hpp), its blocking constants and the earlier parts.

namespace seegrasp::nn::SEEGRASP_ISA {

// ---- general GEMM ----------------------------------------------------------------------------
// op(A) block [ic, ic + mcb) x [pc, pc + kcb) into panels [kcb][kMR], scaled by alpha. A
// non-transposed A is read across its rows: whole kW x kW blocks go through a register
// transpose when panels tile a vector (kW a multiple of kMR), the rest element by element.
void pack_a(bool trans, const float* a, int lda, int ic, int mcb, int pc, int kcb, float alpha,
            float* dst) {
  constexpr bool kTransposeBlocks = kW % kMR == 0;
  const int rows_fast = (!trans && kTransposeBlocks) ? mcb / kW * kW : 0;
  const int k_fast = (!trans && kTransposeBlocks) ? kcb / kW * kW : 0;
  if (rows_fast > 0 && k_fast > 0) {
    alignas(64) float block[kW * kW];
    const vf scale = vset1(alpha);
    for (int i0 = 0; i0 < rows_fast; i0 += kW) {
      for (int k = 0; k < k_fast; k += kW) {
        vtranspose(a + std::ptrdiff_t(ic + i0) * lda + pc + k, lda, block, kW);
        for (int kk = 0; kk < kW; ++kk) {
          const vf v = vmul(vload(block + kk * kW), scale);
          vstore(block + kk * kW, v);
          for (int c = 0; c < kW; c += kMR) {
            float* d = dst + std::ptrdiff_t((i0 + c) / kMR) * kcb * kMR + (k + kk) * kMR;
            std::memcpy(d, block + kk * kW + c, sizeof(float) * kMR);
          }
        }
      }
    }
  }
  for (int i0 = 0; i0 < mcb; i0 += kMR) {
    const int rows = imin(kMR, mcb - i0);
    for (int k = 0; k < kcb; ++k) {
      if (i0 < rows_fast && k < k_fast) continue;  // done above
      float* d = dst + k * kMR;
      if (trans) {
        const float* src = a + std::ptrdiff_t(pc + k) * lda + ic + i0;
        for (int i = 0; i < rows; ++i) d[i] = alpha * src[i];
      } else {
        const float* src = a + std::ptrdiff_t(ic + i0) * lda + pc + k;
        for (int i = 0; i < rows; ++i) d[i] = alpha * src[std::ptrdiff_t(i) * lda];
      }
      for (int i = rows; i < kMR; ++i) d[i] = 0.0f;
    }
    dst += std::ptrdiff_t(kcb) * kMR;
  }
}

// op(B) block [pc, pc + kcb) x [jc, jc + ncb) into panels [kcb][kNR].
void pack_b(bool trans, const float* b, int ldb, int pc, int kcb, int jc, int ncb, float* dst) {
  for (int j0 = 0; j0 < ncb; j0 += kNR) {
    const int cols = imin(kNR, ncb - j0);
    for (int k = 0; k < kcb; ++k) {
      float* d = dst + k * kNR;
      if (trans) {
        // Whole kW x kW blocks go through a register transpose (below).
        const float* src = b + std::ptrdiff_t(jc + j0) * ldb + pc + k;
        const int done = (k < kcb / kW * kW) ? cols / kW * kW : 0;
        for (int j = done; j < cols; ++j) d[j] = src[std::ptrdiff_t(j) * ldb];
      } else {
        std::memcpy(d, b + std::ptrdiff_t(pc + k) * ldb + jc + j0, sizeof(float) * cols);
      }
      for (int j = cols; j < kNR; ++j) d[j] = 0.0f;
    }
    if (trans) {
      for (int k = 0; k + kW <= kcb; k += kW) {
        for (int j = 0; j + kW <= cols; j += kW) {
          vtranspose(b + std::ptrdiff_t(jc + j0 + j) * ldb + pc + k, ldb, dst + k * kNR + j, kNR);
        }
      }
    }
    dst += std::ptrdiff_t(kcb) * kNR;
  }
}

std::size_t gemm_workspace(int m, int n, int k) {
  if (m <= 0 || n <= 0 || k <= 0) return 0;
  const std::size_t kcb = std::size_t(imin(k, kKC));
  return kcb * std::size_t(round_up(imin(m, kMC), kMR)) +
         kcb * std::size_t(round_up(imin(n, kNC), kNR));
}

void gemm(bool trans_a, bool trans_b, int m, int n, int k, float alpha, const float* a, int lda,
          const float* b, int ldb, float beta, float* c, int ldc, float* workspace) {
  if (m <= 0 || n <= 0) return;
  if (beta == 0.0f) {
    for (int i = 0; i < m; ++i) std::memset(c + std::ptrdiff_t(i) * ldc, 0, sizeof(float) * n);
  } else if (beta != 1.0f) {
    for (int i = 0; i < m; ++i) {
      float* row = c + std::ptrdiff_t(i) * ldc;
      for (int j = 0; j < n; ++j) row[j] *= beta;
    }
  }
  if (k <= 0 || alpha == 0.0f) return;
  const int kc_max = imin(k, kKC);
  float* packed_a = workspace;
  float* packed_b = workspace + std::ptrdiff_t(kc_max) * round_up(imin(m, kMC), kMR);
  for (int jc = 0; jc < n; jc += kNC) {
    const int ncb = imin(kNC, n - jc);
    for (int pc = 0; pc < k; pc += kKC) {
      const int kcb = imin(kKC, k - pc);
      pack_b(trans_b, b, ldb, pc, kcb, jc, ncb, packed_b);
      for (int ic = 0; ic < m; ic += kMC) {
        const int mcb = imin(kMC, m - ic);
        pack_a(trans_a, a, lda, ic, mcb, pc, kcb, alpha, packed_a);
        for (int j0 = 0; j0 < ncb; j0 += kNR) {
          const float* bp = packed_b + std::ptrdiff_t(j0 / kNR) * kcb * kNR;
          for (int i0 = 0; i0 < mcb; i0 += kMR) {
            const float* ap = packed_a + std::ptrdiff_t(i0 / kMR) * kcb * kMR;
            tile<kMR, kNV>(kcb, ap, kMR, 1, bp, kNR, kW,
                           c + std::ptrdiff_t(ic + i0) * ldc + jc + j0, ldc,
                           imin(kMR, mcb - i0), imin(kNR, ncb - j0), Init::Load, nullptr, false);
          }
        }
      }
    }
  }
}

}  // namespace seegrasp::nn::SEEGRASP_ISA
