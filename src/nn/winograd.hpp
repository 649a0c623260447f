#pragma once
// Winograd's minimal filtering F(m x m, r x r) as the three matrices of Lavin and Gray's
// formulation, Y = A^T [(G g G^T) * (B^T d B)] A, built from interpolation points (Toom-Cook):
// 0, 1, -1, 2, -2, 1/2, -1/2 (as many as needed) and infinity. Internal to the nn module.
#include <vector>

namespace seegrasp::nn::detail {

struct WinogradMatrices {
  int m = 0, r = 0, alpha = 0;  // alpha = m + r - 1
  std::vector<float> bt;        // alpha x alpha
  std::vector<float> g;         // alpha x r
  std::vector<float> at;        // m x alpha
};

// m in [2, 6], r in {3, 5}, alpha <= 8. Throws std::logic_error otherwise.
WinogradMatrices winograd_matrices(int m, int r);

}  // namespace seegrasp::nn::detail
