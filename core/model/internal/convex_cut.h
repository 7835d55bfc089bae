// Plane polygon pieces for cutting navigation-only floors (bim_semantics.cc): the convex hull
// of a set of points, and what is left of a triangle once a convex polygon is taken out of it.
// All polygons are in the x-y plane, counter-clockwise. Thread safety: pure functions.
#ifndef COVPLAN_CORE_MODEL_INTERNAL_CONVEX_CUT_H_
#define COVPLAN_CORE_MODEL_INTERNAL_CONVEX_CUT_H_

#include <Eigen/Core>
#include <array>
#include <vector>

namespace covplan::internal {

using Polygon2d = std::vector<Eigen::Vector2d>;

// Counter-clockwise hull without repeated points (Boost.Geometry's convex_hull); fewer than
// three points for degenerate input.
Polygon2d ConvexHull(const std::vector<Eigen::Vector2d>& points);

// Triangle `tri` (counter-clockwise) less the convex polygon `cut` (counter-clockwise), as
// convex counter-clockwise pieces that tile the remainder: piece i is the part of the triangle
// inside cut's edges 0..i-1 and outside edge i. Pieces under `min_area` are dropped. The whole
// triangle comes back when `cut` has fewer than three points or does not overlap it.
std::vector<Polygon2d> SubtractConvex(const std::array<Eigen::Vector2d, 3>& tri,
                                      const Polygon2d& cut, double min_area = 1e-6);

// Signed area (positive when counter-clockwise).
double SignedArea(const Polygon2d& polygon);

}  // namespace covplan::internal

#endif  // COVPLAN_CORE_MODEL_INTERNAL_CONVEX_CUT_H_
