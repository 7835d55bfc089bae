#include "core/model/internal/convex_cut.h"

#include <boost/geometry.hpp>
#include <boost/geometry/geometries/multi_point.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/polygon.hpp>

namespace covplan::internal {
namespace {

namespace bg = boost::geometry;
using BgPoint = bg::model::d2::point_xy<double>;

// Where `p` lies against the directed line a->b: > 0 left (inside a counter-clockwise edge).
double Side(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
  const Eigen::Vector2d d = b - a, q = p - a;
  return d.x() * q.y() - d.y() * q.x();
}

// Sutherland-Hodgman against one half-plane: keeps the side where sign * Side(a, b, p) >= 0.
Polygon2d ClipHalfPlane(const Polygon2d& poly, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                        double sign) {
  Polygon2d out;
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& p = poly[i];
    const Eigen::Vector2d& q = poly[(i + 1) % n];
    const double sp = sign * Side(a, b, p), sq = sign * Side(a, b, q);
    if (sp >= 0) out.push_back(p);
    if ((sp >= 0) != (sq >= 0)) out.push_back(p + (q - p) * (sp / (sp - sq)));
  }
  return out;
}

}  // namespace

double SignedArea(const Polygon2d& polygon) {
  double a = 0.0;
  for (size_t i = 0; i < polygon.size(); ++i) {
    const Eigen::Vector2d& p = polygon[i];
    const Eigen::Vector2d& q = polygon[(i + 1) % polygon.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * a;
}

Polygon2d ConvexHull(const std::vector<Eigen::Vector2d>& points) {
  bg::model::multi_point<BgPoint> in;
  for (const auto& p : points) in.emplace_back(p.x(), p.y());
  bg::model::polygon<BgPoint, /*ClockWise=*/false, /*Closed=*/false> hull;
  bg::convex_hull(in, hull);
  Polygon2d out;
  for (const auto& p : hull.outer()) {
    const Eigen::Vector2d v(p.x(), p.y());
    if (out.empty() || (v - out.back()).squaredNorm() > 0) out.push_back(v);
  }
  while (out.size() > 1 && (out.front() - out.back()).squaredNorm() == 0) out.pop_back();
  if (out.size() >= 3 && SignedArea(out) < 0) std::reverse(out.begin(), out.end());
  return out;
}

std::vector<Polygon2d> SubtractConvex(const std::array<Eigen::Vector2d, 3>& tri,
                                      const Polygon2d& cut, double min_area) {
  Polygon2d rest(tri.begin(), tri.end());
  if (cut.size() < 3) return {rest};
  std::vector<Polygon2d> pieces;
  for (size_t i = 0; i < cut.size() && rest.size() >= 3; ++i) {
    const Eigen::Vector2d& a = cut[i];
    const Eigen::Vector2d& b = cut[(i + 1) % cut.size()];
    Polygon2d outside = ClipHalfPlane(rest, a, b, -1.0);
    if (outside.size() >= 3 && SignedArea(outside) >= min_area) pieces.push_back(outside);
    rest = ClipHalfPlane(rest, a, b, 1.0);
    if (rest.size() < 3 || SignedArea(rest) < min_area) return pieces;
  }
  return pieces;  // what is left of `rest` lies inside the cut
}

}  // namespace covplan::internal
