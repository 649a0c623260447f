#include "winograd.hpp"

#include <stdexcept>

namespace seegrasp::nn::detail {

WinogradMatrices winograd_matrices(int m, int r) {
  const int n = m + r - 1;
  if (m < 2 || m > 6 || (r != 3 && r != 5) || n > 8) {
    throw std::logic_error("winograd_matrices: unsupported F(m, r)");
  }
  // Small points keep the transforms' entries (and so float32 rounding) small.
  static constexpr double kPoints[7] = {0.0, 1.0, -1.0, 2.0, -2.0, 0.5, -0.5};
  const int finite = n - 1;
  WinogradMatrices w;
  w.m = m;
  w.r = r;
  w.alpha = n;
  w.bt.assign(std::size_t(n) * n, 0.0f);
  w.g.assign(std::size_t(n) * r, 0.0f);
  w.at.assign(std::size_t(m) * n, 0.0f);
  // Coefficients (ascending powers) of prod over points l != skip of (x - p_l); skip < 0 keeps
  // every point.
  const auto product = [&](int skip) {
    std::vector<double> c(1, 1.0);
    for (int l = 0; l < finite; ++l) {
      if (l == skip) continue;
      std::vector<double> next(c.size() + 1, 0.0);
      for (std::size_t i = 0; i < c.size(); ++i) {
        next[i + 1] += c[i];
        next[i] -= kPoints[l] * c[i];
      }
      c = next;
    }
    return c;
  };
  for (int j = 0; j < finite; ++j) {
    const double p = kPoints[j];
    double f = 1.0;  // prod over l != j of (p_j - p_l)
    for (int l = 0; l < finite; ++l) {
      if (l != j) f *= p - kPoints[l];
    }
    double power = 1.0;
    for (int i = 0; i < m; ++i, power *= p) w.at[std::size_t(i) * n + j] = static_cast<float>(power);
    power = 1.0;
    for (int k = 0; k < r; ++k, power *= p) {
      w.g[std::size_t(j) * r + k] = static_cast<float>(power / f);
    }
    const std::vector<double> c = product(j);
    for (std::size_t l = 0; l < c.size(); ++l) w.bt[std::size_t(j) * n + l] = static_cast<float>(c[l]);
  }
  // The point at infinity: the leading coefficients.
  w.at[std::size_t(m - 1) * n + finite] = 1.0f;
  w.g[std::size_t(finite) * r + (r - 1)] = 1.0f;
  const std::vector<double> c = product(-1);
  for (std::size_t l = 0; l < c.size(); ++l) w.bt[std::size_t(finite) * n + l] = static_cast<float>(c[l]);
  return w;
}

}  // namespace seegrasp::nn::detail
