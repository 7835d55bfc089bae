// Top-down map of one storey with the plan on it: the storey map (walkable area, walls), the
// targets left uncovered (red), the route legs on this storey (blue) and the viewpoints
// (numbered in visiting order, from 1). `seen`: the plan's VisibilitySets::Seen (targets seen by
// no candidate are drawn paler).
#ifndef COVPLAN_CORE_PLAN_PLAN_MAP_H_
#define COVPLAN_CORE_PLAN_PLAN_MAP_H_

#include "core/model/storey_map.h"
#include "core/plan/plan_builder.h"

namespace covplan {

Image RenderPlanMap(const ModelBundle& bundle, int storey, const PlanResult& plan,
                    const std::vector<char>& seen);

// Every file `covplan plan` writes, as (file name, bytes): plan.json (always first), route.ply,
// uncovered.ply, elements.json and elements.csv (coverage per element, IFC: per GlobalId) and
// plan_storey_N.png (without the PNGs when with_png is false). The service
// stores the same set per job, so a remote plan writes exactly what a local one does.
std::vector<std::pair<std::string, std::string>> PlanFiles(const ModelBundle& bundle,
                                                           const PlanResult& plan, bool with_png);

}  // namespace covplan

#endif  // COVPLAN_CORE_PLAN_PLAN_MAP_H_
