#include "polygon_raster.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "conic_raster.hpp"

namespace seegrasp::sim::detail {

namespace {

double cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

struct Edge {
  Eigen::Vector2d normal;  // unit, pointing inside
  double offset = 0.0;     // normal . x - offset >= 0 inside
  double y_min = 0.0, y_max = 0.0;
  double distance(double x, double y) const { return normal.x() * x + normal.y() * y - offset; }
};

// The interval of the horizontal line at height y inside every edge's half-plane.
bool line_span(const std::vector<Edge>& edges, double y, double& lo, double& hi) {
  lo = -std::numeric_limits<double>::infinity();
  hi = std::numeric_limits<double>::infinity();
  for (const Edge& e : edges) {
    const double rest = e.offset - e.normal.y() * y;  // need normal.x * x >= rest
    if (std::abs(e.normal.x()) < 1e-12) {
      if (rest > 0) return false;
      continue;
    }
    const double bound = rest / e.normal.x();
    if (e.normal.x() > 0) {
      lo = std::max(lo, bound);
    } else {
      hi = std::min(hi, bound);
    }
  }
  return lo <= hi;
}

}  // namespace

void convex_hull(std::vector<Eigen::Vector2d>& points, std::vector<Eigen::Vector2d>& hull) {
  hull.clear();
  std::sort(points.begin(), points.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  points.erase(std::unique(points.begin(), points.end()), points.end());
  const std::size_t n = points.size();
  if (n < 3) {
    hull = points;
    return;
  }
  // Andrew's monotone chain: lower then upper chain, keeping only strict left turns.
  hull.resize(2 * n);
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  for (std::size_t i = n - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);
}

PolygonStats polygon_stats(const std::vector<Eigen::Vector2d>& hull) {
  PolygonStats s;
  if (hull.empty()) return s;
  s.min = s.max = hull[0];
  double twice_area = 0.0;
  Eigen::Vector2d moment = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2d& a = hull[i];
    const Eigen::Vector2d& b = hull[(i + 1) % hull.size()];
    const double w = a.x() * b.y() - b.x() * a.y();
    twice_area += w;
    moment += w * (a + b);
    s.min = s.min.cwiseMin(a);
    s.max = s.max.cwiseMax(a);
  }
  s.area = 0.5 * std::abs(twice_area);
  if (std::abs(twice_area) > 0) s.centroid = moment / (3.0 * twice_area);
  return s;
}

void rasterize_convex_polygon(const std::vector<Eigen::Vector2d>& hull, cv::Mat& mask) {
  const std::size_t n = hull.size();
  if (n < 3) return;
  // Scratch kept per thread: no allocation once the largest polygon has been drawn.
  thread_local std::vector<Edge> edges;
  thread_local std::vector<const Edge*> near;
  edges.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& a = hull[i];
    const Eigen::Vector2d& b = hull[(i + 1) % n];
    const Eigen::Vector2d e = b - a;
    Edge& edge = edges[i];
    edge.normal = Eigen::Vector2d(-e.y(), e.x()) / e.norm();  // left of a counter-clockwise edge
    edge.offset = edge.normal.dot(a);
    edge.y_min = std::min(a.y(), b.y());
    edge.y_max = std::max(a.y(), b.y());
  }
  const PolygonStats stats = polygon_stats(hull);
  const int rows = mask.rows, cols = mask.cols;
  const int row_lo = std::max(0, static_cast<int>(std::floor(stats.min.y() - 1.0)));
  const int row_hi = std::min(rows - 1, static_cast<int>(std::ceil(stats.max.y() + 1.0)));
  const int col_lo = std::max(0, static_cast<int>(std::floor(stats.min.x() - 1.0)));
  const int col_hi = std::min(cols - 1, static_cast<int>(std::ceil(stats.max.x() + 1.0)));
  near.reserve(n);
  constexpr double h = 0.5;
  for (int row = row_lo; row <= row_hi; ++row) {
    const double y = row;
    // Only edges within reach of this row can be the nearest one for its pixels.
    near.clear();
    for (const Edge& e : edges) {
      if (e.y_max >= y - 1.5 && e.y_min <= y + 1.5) near.push_back(&e);
    }
    int in_lo = 1, in_hi = 0;
    double a0, a1, b0, b1;
    if (line_span(edges, y - h, a0, a1) && line_span(edges, y + h, b0, b1)) {
      const double x0 = std::max(a0, b0) + h, x1 = std::min(a1, b1) - h;
      if (x0 <= x1) {
        in_lo = std::max(col_lo, static_cast<int>(std::ceil(x0)));
        in_hi = std::min(col_hi, static_cast<int>(std::floor(x1)));
      }
    }
    std::uint8_t* out = mask.ptr<std::uint8_t>(row);
    const auto edge_pixel = [&](int col) {
      double s = std::numeric_limits<double>::infinity();
      for (const Edge* e : near) s = std::min(s, e->distance(col, y));
      out[col] = near.empty() ? 0 : coverage_byte(0.5 + s);
    };
    if (in_lo <= in_hi) {
      for (int col = col_lo; col < in_lo; ++col) edge_pixel(col);
      std::memset(out + in_lo, 255, static_cast<std::size_t>(in_hi - in_lo + 1));
      for (int col = in_hi + 1; col <= col_hi; ++col) edge_pixel(col);
    } else {
      for (int col = col_lo; col <= col_hi; ++col) edge_pixel(col);
    }
  }
}

}  // namespace seegrasp::sim::detail
