// Parameter sweeps: plans for every combination of a few parameters, reusing what does not
// change. One bundle serves all rows; rows that differ only in selection or TSP parameters
// (selector, min reward, max lost, tsp, return to start) share one reward computation, the
// expensive stage (paper §III-C).
#ifndef COVPLAN_CORE_PLAN_SWEEP_H_
#define COVPLAN_CORE_PLAN_SWEEP_H_

#include "absl/status/statusor.h"
#include "core/model/model_bundle.h"
#include "covplan/v1/plan.pb.h"

namespace covplan {

inline constexpr size_t kMaxSweepRows = 256;

// InvalidArgument when the axes' combinations are more than kMaxSweepRows.
absl::Status CheckSweepSize(const v1::SweepAxes& axes);

// A row that fails (e.g. a bad selector value) carries its error; the sweep goes on.
absl::StatusOr<v1::SweepResult> RunSweep(const ModelBundle& bundle, const v1::PlanOptions& base,
                                         const v1::SweepAxes& axes, Context& ctx);

}  // namespace covplan

#endif  // COVPLAN_CORE_PLAN_SWEEP_H_
