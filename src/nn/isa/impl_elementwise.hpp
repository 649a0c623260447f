// Element-wise steps of training: the ReLU mask of an output gradient and the Adam update.
// A part of kernels_impl.hpp (see there), which includes it once per instruction set after the
// vector vocabulary (simd_*.hpp), its blocking constants and the earlier parts.
//
// Vector lanes and the scalar tail do the same IEEE operations in the same order (no
// contraction into FMA), so every copy and every split gives the same bits.

namespace seegrasp::nn::SEEGRASP_ISA {

// out[i] = a[i] > 0 ? g[i] : 0 (a: the layer's output after its ReLU; NaN in a gives 0).
void relu_mask(const float* a, const float* g, float* out, int n) {
  int i = 0;
  const vf zero = vzero();
  for (; i + kW <= n; i += kW) {
    vstore(out + i, vselect(vgt(vload(a + i), zero), vload(g + i), zero));
  }
  if (i < n) {
    const int rest = n - i;
    vstore_n(out + i, vselect(vgt(vload_n(a + i, rest), zero), vload_n(g + i, rest), zero), rest);
  }
}

// torch.optim.Adam's single-tensor update, element by element, in its operand order:
// m = m b1 + (1 - b1) g; v = v b2 + ((1 - b2) g) g; w += (-step m) / (sqrt(v) / sqrt(bias2) + eps).
inline void adam_lanes(const detail::AdamStep& s, vf& w, vf g, vf& m, vf& v) {
  m = vadd(vmul(m, vset1(s.beta1)), vmul(vset1(s.one_minus_beta1), g));
  v = vadd(vmul(v, vset1(s.beta2)), vmul(vmul(vset1(s.one_minus_beta2), g), g));
  const vf denom = vadd(vdiv(vsqrt(v), vset1(s.bias2_sqrt)), vset1(s.epsilon));
  w = vadd(w, vdiv(vmul(vset1(-s.step_size), m), denom));
}

void adam(const detail::AdamStep& s, std::size_t n, float* w, const float* g, float* m,
          float* v) {
  std::size_t i = 0;
  for (; i + kW <= n; i += kW) {
    vf wv = vload(w + i), mv = vload(m + i), vv = vload(v + i);
    adam_lanes(s, wv, vload(g + i), mv, vv);
    vstore(w + i, wv);
    vstore(m + i, mv);
    vstore(v + i, vv);
  }
  if (i < n) {
    const int rest = int(n - i);
    vf wv = vload_n(w + i, rest), mv = vload_n(m + i, rest), vv = vload_n(v + i, rest);
    adam_lanes(s, wv, vload_n(g + i, rest), mv, vv);
    vstore_n(w + i, wv, rest);
    vstore_n(m + i, mv, rest);
    vstore_n(v + i, vv, rest);
  }
}

}  // namespace seegrasp::nn::SEEGRASP_ISA
