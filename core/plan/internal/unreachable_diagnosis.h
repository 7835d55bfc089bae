// Why the robot cannot reach a walkable part of the building (coverage_report.h): the reason
// in words and the robot-profile field that decides it. On the start's storey (or a storey the
// robot reaches elsewhere) the cause is a closed door, a narrow opening or a step, not told
// apart. On another storey, the IFC's stairs and ramps between the two storeys are measured
// from the bundle's mesh, the one nearest the part first: riser vs max_step_m (with the
// navmesh's height cell), width vs 2 × radius_m, a ramp's slope vs max_slope_deg, and the clear
// height over the lowest-headroom tread (a ray up through the solid mesh) vs height_m. The
// limit is "" when every stair is within all of them (the reason then says so, with their
// measures) or when the model has no IFC elements.
// Thread safety: reads the bundle only.
#ifndef COVPLAN_CORE_PLAN_INTERNAL_UNREACHABLE_DIAGNOSIS_H_
#define COVPLAN_CORE_PLAN_INTERNAL_UNREACHABLE_DIAGNOSIS_H_

#include <string>
#include <utility>

#include "core/model/model_bundle.h"
#include "core/viewpoints/unreachable_parts.h"

namespace covplan::internal {

// {reason, limit}; `storey_reached`: the robot reaches some floor of the part's storey.
std::pair<std::string, std::string> DiagnoseUnreachable(const ModelBundle& bundle,
                                                        const UnreachablePart& part,
                                                        int start_storey, bool storey_reached);

}  // namespace covplan::internal

#endif  // COVPLAN_CORE_PLAN_INTERNAL_UNREACHABLE_DIAGNOSIS_H_
