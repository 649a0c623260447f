// Winograd convolutions, channels last: weight, input and output transforms and products.
// A part of kernels_impl.hpp (see there), which includes it once per instruction set after the
// vector vocabulary (simd_*.hpp), its blocking constants and the earlier parts.

namespace seegrasp::nn::SEEGRASP_ISA {

// ---- Winograd, channels last -----------------------------------------------------------------
// U per xi as panels of kWinoNV vectors of output channels, [panel][in_channel][width] (the
// last panel narrower when the padded channel count is not a whole number of panels): the
// products stream each panel front to back.
std::size_t winograd_weights_floats(const WinogradGeometry& g) {
  return std::size_t(g.alpha) * g.alpha * g.out_channels_padded() * g.in_channels;
}

void winograd_pack_weights(const WinogradGeometry& g, const float* weight, float* packed) {
  constexpr int kCols = kWinoNV * kW;
  const int a = g.alpha, r = g.r, cin = g.in_channels, padded = g.out_channels_padded();
  std::memset(packed, 0, sizeof(float) * winograd_weights_floats(g));
  double gw[16 * 16];
  for (int co = 0; co < g.out_channels; ++co) {
    const int panel = co / kCols, width = imin(kCols, padded - panel * kCols);
    for (int ci = 0; ci < cin; ++ci) {
      const float* f = weight + (std::ptrdiff_t(co) * cin + ci) * r * r;
      // gw = G f (alpha x r), then U = gw G^T (alpha x alpha), in double.
      for (int i = 0; i < a; ++i) {
        for (int l = 0; l < r; ++l) {
          double sum = 0.0;
          for (int k = 0; k < r; ++k) sum += double(g.g[i * r + k]) * f[k * r + l];
          gw[i * r + l] = sum;
        }
      }
      for (int i = 0; i < a; ++i) {
        for (int j = 0; j < a; ++j) {
          double sum = 0.0;
          for (int l = 0; l < r; ++l) sum += gw[i * r + l] * double(g.g[j * r + l]);
          const std::size_t xi = std::size_t(i) * a + j;
          packed[xi * padded * cin + std::size_t(panel) * kCols * cin + std::size_t(ci) * width +
                 (co - panel * kCols)] = static_cast<float>(sum);
        }
      }
    }
  }
}

// V[xi][t][c] = (B^T d_t B)[xi] for tiles [t_begin, t_end), every channel; d_t is tile t's
// alpha x alpha window of the zero-padded input (its top-left at x + tile origin).
template <int A>
void winograd_input_t(const WinogradGeometry& g, const float* x, int t_begin, int t_end,
                      float* v) {
  const int cin = g.in_channels, ts = g.tile_stride;
  const float* bt = g.bt;
  const std::size_t xi_stride = std::size_t(ts) * cin;
  for (int t = t_begin; t < t_end; ++t) {
    float* out = v + std::size_t(t) * cin;
    if (t >= g.tiles) {  // padding tiles: zeros, so that their (unused) products stay finite
      for (int xi = 0; xi < A * A; ++xi) std::memset(out + xi * xi_stride, 0, sizeof(float) * cin);
      continue;
    }
    const int ty = t / g.tiles_x, tx = t % g.tiles_x;
    const float* window =
        x + std::ptrdiff_t(ty * g.m) * g.in_row + std::ptrdiff_t(tx * g.m) * cin;
    for (int c = 0; c < cin; c += kW) {
      const int n = imin(kW, cin - c);
      vf tmp[A][A];  // tmp[u][b] = sum_w d[u][w] B^T[b][w]
      for (int u = 0; u < A; ++u) {
        vf d[A];
#pragma GCC unroll 8
        for (int w = 0; w < A; ++w) {
          d[w] = vload_n(window + std::ptrdiff_t(u) * g.in_row + std::ptrdiff_t(w) * cin + c, n);
        }
#pragma GCC unroll 8
        for (int b = 0; b < A; ++b) {
          vf acc = vmul(vset1(bt[b * A]), d[0]);
#pragma GCC unroll 8
          for (int w = 1; w < A; ++w) acc = vfma(vset1(bt[b * A + w]), d[w], acc);
          tmp[u][b] = acc;
        }
      }
      for (int a = 0; a < A; ++a) {
#pragma GCC unroll 8
        for (int b = 0; b < A; ++b) {
          vf acc = vmul(vset1(bt[a * A]), tmp[0][b]);
#pragma GCC unroll 8
          for (int u = 1; u < A; ++u) acc = vfma(vset1(bt[a * A + u]), tmp[u][b], acc);
          vstore_n(out + (a * A + b) * xi_stride + c, acc, n);
        }
      }
    }
  }
}

void winograd_input(const WinogradGeometry& g, const float* x, int t_begin, int t_end, float* v) {
  switch (g.alpha) {
    case 4: winograd_input_t<4>(g, x, t_begin, t_end, v); break;
    case 6: winograd_input_t<6>(g, x, t_begin, t_end, v); break;
    case 7: winograd_input_t<7>(g, x, t_begin, t_end, v); break;
    case 8: winograd_input_t<8>(g, x, t_begin, t_end, v); break;
    default: break;  // the caller builds only these (winograd.cpp)
  }
}

// M[xi] = V[xi] U[xi]: tiles x output channels [o_begin, o_end) (o_begin a multiple of
// wino_cols), depth in_channels.
void winograd_multiply(const WinogradGeometry& g, const float* v, const float* u, float* mbuf,
                       int o_begin, int o_end) {
  constexpr int kCols = kWinoNV * kW;
  const int ts = g.tile_stride, cin = g.in_channels, ldm = g.out_channels_padded();
  const int a2 = g.alpha * g.alpha;
  // M is [tile][xi][channel]: each tile's products lie together for the output transform.
  for (int xi = 0; xi < a2; ++xi) {
    const float* vx = v + std::size_t(xi) * ts * cin;
    const float* ux = u + std::size_t(xi) * ldm * cin;
    float* mx = mbuf + std::size_t(xi) * ldm;
    for (int o = o_begin; o < o_end; o += kCols) {
      const int cols = imin(kCols, o_end - o), width = imin(kCols, ldm - o);
      const float* b = ux + std::size_t(o) * cin;
      for (int t0 = 0; t0 < g.tiles; t0 += kWinoMR) {
        tile_nv<kWinoMR, kWinoNV>(ceil_div(cols, kW), cin, vx + std::size_t(t0) * cin, 1, cin, b,
                                  width, kW, mx + std::size_t(t0) * a2 * ldm + o,
                                  std::ptrdiff_t(a2) * ldm, imin(kWinoMR, g.tiles - t0), cols,
                                  Init::Zero, nullptr, false);
      }
    }
  }
}

// y at pixel (oy, ox), channel o: y[oy * out_row + ox * out_channels + o] = (A^T M A)[...] +
// bias, max(., 0) if relu; output channels [o_begin, o_end).
template <int A, int M>
void winograd_output_t(const WinogradGeometry& g, const float* mbuf, const float* bias, float* y,
                       int o_begin, int o_end, bool relu) {
  const int ldm = g.out_channels_padded(), cout = g.out_channels;
  const float* at = g.at;
  const std::size_t xi_stride = ldm;
  for (int t = 0; t < g.tiles; ++t) {
    const int ty = t / g.tiles_x, tx = t % g.tiles_x;
    const int rows = imin(M, g.height - ty * M), cols = imin(M, g.width - tx * M);
    float* tile_out = y + std::ptrdiff_t(ty * M) * g.out_row + std::ptrdiff_t(tx * M) * cout;
    for (int o = o_begin; o < o_end; o += kW) {
      const int n = imin(kW, o_end - o);
      const float* mt = mbuf + std::size_t(t) * A * A * ldm + o;
      vf tmp[M][A];  // tmp[i][b] = sum_a A^T[i][a] M[a][b]
#pragma GCC unroll 8
      for (int b = 0; b < A; ++b) {
        vf col[A];
#pragma GCC unroll 8
        for (int a = 0; a < A; ++a) col[a] = vload(mt + (a * A + b) * xi_stride);
#pragma GCC unroll 8
        for (int i = 0; i < M; ++i) {
          vf acc = vmul(vset1(at[i * A]), col[0]);
#pragma GCC unroll 8
          for (int a = 1; a < A; ++a) acc = vfma(vset1(at[i * A + a]), col[a], acc);
          tmp[i][b] = acc;
        }
      }
      const vf bv = vload_n(bias + o, n);
      for (int i = 0; i < rows; ++i) {
        for (int j = 0; j < cols; ++j) {
          vf acc = bv;
#pragma GCC unroll 8
          for (int b = 0; b < A; ++b) acc = vfma(vset1(at[j * A + b]), tmp[i][b], acc);
          if (relu) acc = vmax(acc, vzero());
          vstore_n(tile_out + std::ptrdiff_t(i) * g.out_row + std::ptrdiff_t(j) * cout + o, acc,
                   n);
        }
      }
    }
  }
}

void winograd_output(const WinogradGeometry& g, const float* m, const float* bias, float* y,
                     int o_begin, int o_end, bool relu) {
  if (g.alpha == 4 && g.m == 2) {
    winograd_output_t<4, 2>(g, m, bias, y, o_begin, o_end, relu);
  } else if (g.alpha == 6 && g.m == 4) {
    winograd_output_t<6, 4>(g, m, bias, y, o_begin, o_end, relu);
  } else if (g.alpha == 6 && g.m == 2) {
    winograd_output_t<6, 2>(g, m, bias, y, o_begin, o_end, relu);
  } else if (g.alpha == 7 && g.m == 3) {
    winograd_output_t<7, 3>(g, m, bias, y, o_begin, o_end, relu);
  } else if (g.alpha == 8 && g.m == 6) {
    winograd_output_t<8, 6>(g, m, bias, y, o_begin, o_end, relu);
  }
}

}  // namespace seegrasp::nn::SEEGRASP_ISA
