// PlanOptions (what a client sends: the `covplan plan` options as a message) to the core's
// PlanRequest, with the defaults and checks the CLI applies, so a service job and a local run
// of the same options give the same plan.
#ifndef COVPLAN_CORE_PLAN_PLAN_OPTIONS_H_
#define COVPLAN_CORE_PLAN_PLAN_OPTIONS_H_

#include "absl/status/statusor.h"
#include "core/plan/plan_builder.h"
#include "covplan/v1/plan.pb.h"

namespace covplan {

// The sensor defaults to the bundle's robot's (then vlp16).
absl::StatusOr<PlanRequest> ToPlanRequest(const v1::PlanOptions& options,
                                          const ModelBundle& bundle);

}  // namespace covplan

#endif  // COVPLAN_CORE_PLAN_PLAN_OPTIONS_H_
