// Top-down map of one storey (+y up in the image): walkable navmesh area of that storey in
// green (tan where the robot cannot reach it from the start, when told), geometry 0.3–1.6 m above
// the floor (walls, furniture) in black, everything else white. For engineers to check a conversion
// at a glance; the plan stage draws routes on the same base.
#ifndef COVPLAN_CORE_MODEL_STOREY_MAP_H_
#define COVPLAN_CORE_MODEL_STOREY_MAP_H_

#include "core/model/model_bundle.h"
#include "core/util/image.h"

namespace covplan {

struct MapFrame {
  double min_x = 0, max_y = 0;  // model coordinates of the top-left pixel corner
  double pixel_m = 0.05;
  int ToPixelX(double x) const { return static_cast<int>((x - min_x) / pixel_m); }
  int ToPixelY(double y) const { return static_cast<int>((max_y - y) / pixel_m); }
};

// The pixel size of a storey map: finest_m, coarser where a side would pass 4,000 pixels.
double StoreyMapPixelM(const ModelBundle& bundle, double finest_m);

// pixel_m = 0 picks StoreyMapPixelM(bundle, 0.05). With `reachable`
// (navmesh polygon refs, sorted), walkable polygons not in it are drawn in the unreachable
// colour (kUnreachableFloor) instead of green.
Image RenderStoreyMap(const ModelBundle& bundle, int storey, double pixel_m, MapFrame* frame,
                      const std::vector<uint64_t>* reachable = nullptr);

inline constexpr Rgb kReachableFloor = {150, 210, 150};
inline constexpr Rgb kUnreachableFloor = {222, 200, 150};
inline constexpr Rgb kObstacle = {20, 20, 20};

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_STOREY_MAP_H_
