#pragma once
// Convex hull of projected points and anti-aliased rasterisation of a convex polygon: the
// silhouettes of boxes (the hull of the projected corners) and cylinders (the hull of the two
// projected cap circles, sampled finely). Private to seegrasp::sim.
//
// A pixel's value is 255 * clamp(0.5 + s, 0, 1) with s = min over the edges of the signed distance
// (px, positive inside) of the pixel centre to the edge's line: the exact distance to the edge
// for pixels inside, a close lower bound just outside (the ramp the conic silhouettes use).
// Pixels whose whole square is inside are set without evaluation.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

namespace seegrasp::sim::detail {

// The convex hull of `points` (px), counter-clockwise in a y-down image (clockwise on screen),
// without collinear points; `points` is reordered. Fewer than 3 distinct points give what there is.
void convex_hull(std::vector<Eigen::Vector2d>& points, std::vector<Eigen::Vector2d>& hull);

struct PolygonStats {
  double area = 0.0;                                // px^2
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();  // px
  Eigen::Vector2d min = Eigen::Vector2d::Zero(), max = Eigen::Vector2d::Zero();  // bounding box
};
PolygonStats polygon_stats(const std::vector<Eigen::Vector2d>& hull);

// Rasterises the convex polygon `hull` (px, as convex_hull returns it, >= 3 vertices) into `mask`
// (CV_8UC1, already cleared), over the part of its bounding box inside the image.
void rasterize_convex_polygon(const std::vector<Eigen::Vector2d>& hull, cv::Mat& mask);

}  // namespace seegrasp::sim::detail
