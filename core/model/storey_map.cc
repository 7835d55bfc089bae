#include "core/model/storey_map.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>

namespace covplan {
namespace {

bool InsidePolygon(const std::vector<Eigen::Vector3f>& poly, double x, double y) {
  bool inside = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const double xi = poly[i].x(), yi = poly[i].y(), xj = poly[j].x(), yj = poly[j].y();
    if ((yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi) inside = !inside;
  }
  return inside;
}

}  // namespace

double StoreyMapPixelM(const ModelBundle& b, double finest_m) {
  const auto& bbox = b.manifest.stats().bbox();
  // The image spans the box and 0.5 m around it.
  const double extent_m =
      std::max(bbox.max().x() - bbox.min().x(), bbox.max().y() - bbox.min().y()) + 1.0;
  return std::max(finest_m, extent_m / 4000.0);
}

Image RenderStoreyMap(const ModelBundle& b, int storey, double pixel_m, MapFrame* frame_out,
                      const std::vector<uint64_t>* reachable) {
  const auto& bbox = b.manifest.stats().bbox();
  const double width_m = bbox.max().x() - bbox.min().x(),
               height_m = bbox.max().y() - bbox.min().y();
  if (pixel_m <= 0) pixel_m = StoreyMapPixelM(b, 0.05);
  MapFrame frame{bbox.min().x() - 0.5, bbox.max().y() + 0.5, pixel_m};
  const int w = static_cast<int>(std::ceil((width_m + 1.0) / pixel_m));
  const int h = static_cast<int>(std::ceil((height_m + 1.0) / pixel_m));
  Image image(w, h);
  const double floor_z = b.storeys[storey].height_m;

  // Obstacles first, walkable area over them: a raised part of the storey (a platform the
  // robot can drive onto) is geometry in the obstacle band but must show as walkable.
  const octomap::OcTree& tree = *b.occupancy;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const double half = it.getSize() / 2.0;
    const double z = it.getZ();
    if (z + half < floor_z + 0.3 || z - half > floor_z + 1.6) continue;
    image.FillRect(frame.ToPixelX(it.getX() - half), frame.ToPixelY(it.getY() + half),
                   frame.ToPixelX(it.getX() + half), frame.ToPixelY(it.getY() - half), kObstacle);
  }
  for (const auto& poly : b.navmesh->Polygons()) {
    if (StoreyOf(b.storeys, poly.centroid.z()) != storey) continue;
    const Rgb colour =
        reachable == nullptr || std::binary_search(reachable->begin(), reachable->end(), poly.ref)
            ? kReachableFloor
            : kUnreachableFloor;
    float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
    for (const auto& v : poly.vertices) {
      x0 = std::min(x0, v.x());
      y0 = std::min(y0, v.y());
      x1 = std::max(x1, v.x());
      y1 = std::max(y1, v.y());
    }
    for (int py = frame.ToPixelY(y1); py <= frame.ToPixelY(y0); ++py) {
      for (int px = frame.ToPixelX(x0); px <= frame.ToPixelX(x1); ++px) {
        const double x = frame.min_x + (px + 0.5) * pixel_m, y = frame.max_y - (py + 0.5) * pixel_m;
        if (InsidePolygon(poly.vertices, x, y)) image.Set(px, py, colour);
      }
    }
  }
  if (frame_out != nullptr) *frame_out = frame;
  return image;
}

}  // namespace covplan
