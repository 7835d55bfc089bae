// The plan's storey maps and the set of files `covplan plan` writes.
//
// A storey map is for a person to read without the docs: a title (model, storey, floor height)
// and the storey's coverage figures; the floor at 50 px per metre (coarser where the long side
// would pass 4,000 px), reachable floor green and floor the robot cannot reach tan, walls and
// obstacles black; what is left uncovered, in 0.2 m cells: red where a candidate could see it,
// pink where none can; the route on this storey (blue), the start, where the route leaves for or
// arrives from another storey (purple triangles), the stops numbered in visiting order from 1
// with labels that overlap neither each other nor a stop; axes in metres of the plan's frame, a
// legend, a scale bar and the +y arrow.
#ifndef COVPLAN_CORE_PLAN_PLAN_MAP_H_
#define COVPLAN_CORE_PLAN_PLAN_MAP_H_

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/model/storey_map.h"
#include "core/plan/plan_builder.h"
#include "core/util/canvas.h"

namespace covplan {

// Where things went on a map (pixels of the canvas), for tests and callers that crop.
struct PlanMapLayout {
  double pixel_m = 0.02;
  int map_x = 0, map_y = 0, map_w = 0, map_h = 0;  // the floor's rectangle
  int legend_x = 0, legend_y = 0, legend_w = 0, legend_h = 0;
  int stops = 0;           // stops drawn on this storey
  int label_overlaps = 0;  // stop labels that found no free place
};

// `seen`: the plan's VisibilitySets::Seen (which targets some candidate sees).
std::unique_ptr<Canvas> RenderPlanMap(const ModelBundle& bundle, int storey, const PlanResult& plan,
                                      const std::vector<char>& seen,
                                      PlanMapLayout* layout = nullptr);

// Every file `covplan plan` writes, as (file name, bytes): plan.json (always first), route.ply,
// uncovered.ply, elements.json and elements.csv (coverage per element, IFC: per GlobalId), the
// robot-stack exports (robot_exports.h: map_storey_N.pgm/.yaml, waypoints_storey_N.yaml,
// stops.csv) and plan_storey_N.png (without the PNGs when with_png is false). The service
// stores the same set per job, so a remote plan writes exactly what a local one does.
std::vector<std::pair<std::string, std::string>> PlanFiles(const ModelBundle& bundle,
                                                           const PlanResult& plan, bool with_png);

}  // namespace covplan

#endif  // COVPLAN_CORE_PLAN_PLAN_MAP_H_
