// Top-down map of one storey with the plan on it: the storey map (walkable area, walls), the
// targets left uncovered (red), the route legs on this storey (blue) and the viewpoints
// (numbered in visiting order, from 1).
#ifndef COVPLAN_CORE_PLAN_PLAN_MAP_H_
#define COVPLAN_CORE_PLAN_PLAN_MAP_H_

#include "core/model/storey_map.h"
#include "core/plan/plan_builder.h"

namespace covplan {

Image RenderPlanMap(const ModelBundle& bundle, int storey, const PlanResult& plan);

}  // namespace covplan

#endif  // COVPLAN_CORE_PLAN_PLAN_MAP_H_
