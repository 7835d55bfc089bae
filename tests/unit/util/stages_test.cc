#include "core/util/stages.h"

#include <gtest/gtest.h>

namespace covplan::stages {
namespace {

TEST(Stages, PlanProgressRunsFromZeroToOneInStageOrder) {
  double last = 0;
  for (const PlanStage& s : kPlanStages) {
    EXPECT_NEAR(PlanFractionDone(s.name, 0.0), last, 1e-12) << s.name;
    const double end = PlanFractionDone(s.name, 1.0);
    EXPECT_GT(end, last) << s.name;
    last = end;
  }
  EXPECT_NEAR(last, 1.0, 1e-12);
  EXPECT_NEAR(PlanFractionDone(kReward, 0.5), 0.05 + 0.5 * 0.68, 1e-12);
  EXPECT_EQ(PlanFractionDone(kSweep, 0.25), 0.25);
  EXPECT_EQ(PlanFractionDone("no such stage", 0.5), 0.0);
}

TEST(Stages, ModelStagesAreNotPlanStages) {
  for (std::string_view s : kModelStages) EXPECT_TRUE(IsModelStage(s)) << s;
  EXPECT_TRUE(IsModelStage(kCacheLoad));
  for (const PlanStage& s : kPlanStages) EXPECT_FALSE(IsModelStage(s.name)) << s.name;
}

}  // namespace
}  // namespace covplan::stages
