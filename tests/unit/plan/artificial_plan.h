// The plan the plan-output tests draw and export: the artificial building, sensor vlp16, start
// (1.5, 1.5, 0), seed 1. Made once per test process.
#ifndef COVPLAN_TESTS_UNIT_PLAN_ARTIFICIAL_PLAN_H_
#define COVPLAN_TESTS_UNIT_PLAN_ARTIFICIAL_PLAN_H_

#include <gtest/gtest.h>

#include "core/model/profile_loader.h"
#include "core/plan/plan_builder.h"
#include "tests/support/test_meshes.h"

namespace covplan::testing_util {

inline const PlanResult& ArtificialPlan() {
  static const PlanResult* plan = [] {
    PlanRequest r;
    r.project_id = "test";
    r.viewpoints.sensor = *LoadSensorProfile("vlp16");
    r.viewpoints.start = Eigen::Vector3f(1.5f, 1.5f, 0);
    r.viewpoints.seed = 1;
    Context ctx;
    auto result = BuildPlan(ArtificialBundle(), r, ctx);
    EXPECT_TRUE(result.ok()) << result.status();
    return result.ok() ? new PlanResult(std::move(*result)) : new PlanResult();
  }();
  return *plan;
}

}  // namespace covplan::testing_util

#endif  // COVPLAN_TESTS_UNIT_PLAN_ARTIFICIAL_PLAN_H_
