// The coverage report of a plan (docs/plan-json.md, "Coverage report"), stated
// whole: every target is
//   covered                 seen by a chosen viewpoint;
//   below_min_reward        seen by some candidate on the reachable floor, none chosen;
//   in_unreachable_parts    seen only from a walkable part the robot cannot reach
//                           (FindUnreachableParts), attributed to the largest such part;
//   not_observable          seen from no floor at all (exterior faces, undersides, voids).
// Observable = covered + below_min_reward; the headline is covered / observable. Areas are
// points × (target surface / target points). Per storey and per element as well; for each
// unreachable part, the robot-profile limit that keeps the robot off it where the IFC's stairs
// and ramps tell (riser vs max_step_m, slope vs max_slope_deg, clear width vs 2 × radius_m,
// headroom vs height_m; internal/unreachable_diagnosis.h).
// Warnings (added to ctx): observable coverage below 95 %, a start outside the building (no roof
// above it), the start's storey reached on less than half of its floor, each unreachable part.
#ifndef COVPLAN_CORE_PLAN_COVERAGE_REPORT_H_
#define COVPLAN_CORE_PLAN_COVERAGE_REPORT_H_

#include "core/model/model_bundle.h"
#include "core/util/context.h"
#include "core/viewpoints/viewpoint_stage.h"
#include "covplan/v1/plan.pb.h"

namespace covplan {

v1::CoverageReport BuildCoverageReport(const ModelBundle& bundle, const ViewpointResult& result,
                                       Context& ctx);

// Writes the per-element table as CSV (a header line, then one row per element).
std::string ElementCoverageCsv(const v1::CoverageReport& report);

}  // namespace covplan

#endif  // COVPLAN_CORE_PLAN_COVERAGE_REPORT_H_
