// Max pools over channels-last maps: without argmax (the tick) and with it (training).
// A part of kernels_impl.hpp (see there), which includes it once per instruction set after the
// vector vocabulary (simd_*.hpp), its blocking constants and the earlier parts.

namespace seegrasp::nn::SEEGRASP_ISA {

// ---- max pool, channels last -----------------------------------------------------------------
// PyTorch's NaN rule (a NaN in the window wins): max, then x where x is NaN.
inline vf max_keep_nan(vf acc, vf x) { return vblend_nan(vmax(x, acc), x); }

void maxpool_hwc(const detail::PoolHwc& p, const float* x, float* y, int c_begin, int c_end) {
  for (int oy = 0; oy < p.out_height; ++oy) {
    for (int ox = 0; ox < p.out_width; ++ox) {
      const float* window = x + std::ptrdiff_t(oy * p.stride) * p.in_row +
                            std::ptrdiff_t(ox * p.stride) * p.channels;
      float* out = y + std::ptrdiff_t(oy) * p.out_row + std::ptrdiff_t(ox) * p.channels;
      for (int c = c_begin; c < c_end; c += kW) {
        const int n = imin(kW, c_end - c);
        vf acc = vload_n(window + c, n);
        for (int ky = 0; ky < p.kernel; ++ky) {
          for (int kx = 0; kx < p.kernel; ++kx) {
            acc = max_keep_nan(acc, vload_n(window + std::ptrdiff_t(ky) * p.in_row +
                                                std::ptrdiff_t(kx) * p.channels + c,
                                            n));
          }
        }
        vstore_n(out + c, acc, n);
      }
    }
  }
}

// The same with the winning pixel of each output (training keeps it for the backward pass).
void maxpool_hwc_argmax(const detail::PoolHwc& p, int in_width, const float* x, float* y,
                        std::int32_t* argmax) {
  for (int oy = 0; oy < p.out_height; ++oy) {
    for (int ox = 0; ox < p.out_width; ++ox) {
      const int iy0 = oy * p.stride, ix0 = ox * p.stride;
      const float* window = x + std::ptrdiff_t(iy0) * p.in_row + std::ptrdiff_t(ix0) * p.channels;
      float* out = y + std::ptrdiff_t(oy) * p.out_row + std::ptrdiff_t(ox) * p.channels;
      std::int32_t* arg = argmax + (std::ptrdiff_t(oy) * p.out_width + ox) * p.channels;
      for (int c = 0; c < p.channels; c += kW) {
        const int n = imin(kW, p.channels - c);
        vf best = vload_n(window + c, n);
        vi where = vset1_index(iy0 * in_width + ix0);
        for (int ky = 0; ky < p.kernel; ++ky) {
          for (int kx = 0; kx < p.kernel; ++kx) {
            if (ky == 0 && kx == 0) continue;
            const vf v = vload_n(window + std::ptrdiff_t(ky) * p.in_row +
                                     std::ptrdiff_t(kx) * p.channels + c,
                                 n);
            const vm better = vor_mask(vgt(v, best), visnan(v));
            best = vselect(better, v, best);
            where = vselect_index(better, vset1_index((iy0 + ky) * in_width + ix0 + kx), where);
          }
        }
        vstore_n(out + c, best, n);
        vstore_index_n(arg + c, where, n);
      }
    }
  }
}

}  // namespace seegrasp::nn::SEEGRASP_ISA
