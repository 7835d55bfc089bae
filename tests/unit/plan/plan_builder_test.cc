#include "core/plan/plan_builder.h"

#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>

#include "core/execution/plan_visibility.h"
#include "core/model/model_bundle.h"
#include "core/model/profile_loader.h"
#include "core/plan/plan_export.h"
#include "core/plan/plan_options.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

class PlanOnArtificial : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { bundle_ = &testing_util::ArtificialBundle(); }
  static PlanRequest Request(uint64_t seed = 1) {
    PlanRequest r;
    r.project_id = "test";
    r.viewpoints.sensor = *LoadSensorProfile("vlp16");
    r.viewpoints.start = Eigen::Vector3f(1.5f, 1.5f, 0);
    r.viewpoints.seed = seed;
    return r;
  }
  static const ModelBundle* bundle_;
};
const ModelBundle* PlanOnArtificial::bundle_ = nullptr;

// A cancel is noticed in the stage it arrives in, not at the next stage boundary, and within
// 0.5 s (issue 21): a job's cancel and a server's SIGTERM end a plan within the stage's current
// unit of work. Every stage of a greedy plan (the reward stage also once under way), and the
// mip selector's selection and mission-time stages.
TEST_F(PlanOnArtificial, CancelIsNoticedInEveryStageWithinHalfASecond) {
  using Clock = std::chrono::steady_clock;
  for (const bool mip : {false, true}) {
    // The mip selector's plan shares every stage but its own two with the greedy one's; 0.05 of
    // its selection is the candidate refinement's second round (of four, each 0.05).
    const std::vector<std::pair<std::string, double>> points =
        mip ? std::vector<std::pair<std::string, double>>{{"selection", 0.0},
                                                          {"selection", 0.05},  // refinement
                                                          {"mission", 0.0}}
            : std::vector<std::pair<std::string, double>>{
                  {"candidates", 0.0},   {"reward", 0.0},    {"reward", 0.3},
                  {"reachability", 0.0}, {"selection", 0.0}, {"tsp_costs", 0.0},
                  {"tsp_order", 0.0},    {"route", 0.0}};
    for (const auto& [stage, at] : points) {
      std::atomic<bool> cancel{false};
      Clock::time_point cancelled_at;
      Context ctx([](LogLevel, std::string_view) {},
                  [&](const ProgressReport& r) {
                    if (r.stage == stage && r.fraction >= at && !cancel) {
                      cancelled_at = Clock::now();
                      cancel = true;
                    }
                  });
      ctx.set_cancel_token(&cancel);
      PlanRequest request = Request();
      if (mip) {
        request.viewpoints.selection.selector = Selector::kMip;
        request.viewpoints.selection.coverage_target = 0.99;
        request.objective = Objective::kMissionTime;
        request.viewpoints.refinement.search_work = 200'000'000;  // the same code, sooner
      }
      auto r = BuildPlan(*bundle_, request, ctx);
      const double seconds = std::chrono::duration<double>(Clock::now() - cancelled_at).count();
      const std::string where = stage + " at " + std::to_string(at) + (mip ? " (mip)" : "");
      ASSERT_TRUE(cancel) << where << ": the stage never reported that far";
      ASSERT_EQ(r.status().code(), absl::StatusCode::kCancelled) << where << ": " << r.status();
      EXPECT_EQ(r.status().message(), "cancelled during " + stage) << where;
#ifdef COVPLAN_SANITIZED
      constexpr double kBound_s = 2.5;  // the sanitizers slow every unit of work down
#else
      constexpr double kBound_s = 0.5;
#endif
      EXPECT_LT(seconds, kBound_s) << where;
    }
  }
}

// The work estimate behind the server's and the CLI's limit counts the pairs the reward stage
// tests: the targets within range of each candidate (without the cull), slightly over.
TEST_F(PlanOnArtificial, TheWorkEstimateIsThePairsInRange) {
  PlanRequest request = Request();
  request.viewpoints.visibility.cull_samples = 0;  // every pair in range is tested
  auto estimate = EstimatePlan(request, *bundle_);
  ASSERT_TRUE(estimate.ok()) << estimate.status();
  Context ctx;
  auto rewards = ComputeRewardsOnly(*bundle_, request.viewpoints, ctx);
  ASSERT_TRUE(rewards.ok()) << rewards.status();
  EXPECT_EQ(estimate->candidates, rewards->candidates.candidates.size());
  const double tested =
      static_cast<double>(rewards->rewards.stats.tested[static_cast<int>(Check::kRangeFov)]);
  EXPECT_GE(estimate->candidate_target_pairs, 0.9 * tested);
  EXPECT_LE(estimate->candidate_target_pairs, 1.5 * tested);
  EXPECT_LT(estimate->targets_in_range, static_cast<double>(bundle_->targets.size()));
  // Over a limit: the error names it and the way out.
  const absl::Status refused = CheckPlanSize(*estimate, 1e6, "--limit", "a larger --spacing");
  EXPECT_EQ(refused.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_NE(refused.message().find("--limit"), std::string_view::npos) << refused;
  EXPECT_NE(refused.message().find("a larger --spacing"), std::string_view::npos) << refused;
  EXPECT_TRUE(CheckPlanSize(*estimate, 0, "--limit", "").ok()) << "0: no limit";
  EXPECT_TRUE(CheckPlanSize(*estimate, 1e12, "--limit", "").ok());

  // The mip selector's refinement may add candidates: the estimate counts the most it adds.
  request.viewpoints.selection.selector = Selector::kMip;
  auto with_refinement = EstimatePlan(request, *bundle_);
  ASSERT_TRUE(with_refinement.ok());
  EXPECT_EQ(with_refinement->candidates,
            estimate->candidates +
                MaxRefinedCandidates(request.viewpoints.refinement, estimate->candidates));
  EXPECT_GT(with_refinement->candidates, estimate->candidates);
}

TEST_F(PlanOnArtificial, EndToEnd) {
  Context ctx;
  auto r = BuildPlan(*bundle_, Request(), ctx);
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Plan& plan = r->plan;
  ASSERT_GT(plan.viewpoints_size(), 2);
  // No viewpoint in the doorless room (x 12.1..15.8, y 8.6..11.3).
  for (const auto& v : plan.viewpoints()) {
    EXPECT_FALSE(v.base_position().x() > 12.1 && v.base_position().y() > 8.6);
  }
  // Coverage of the targets some candidate can see.
  const auto& m = plan.metrics();
  const double visible = m.target_point_count() - m.unseen_target_count();
  EXPECT_GE(m.covered_target_count() / visible, 0.95);
  // Greedy: the grid's candidates alone.
  EXPECT_EQ(plan.request().refinement_rounds(), 0u);
  EXPECT_EQ(m.refined_candidate_count(), 0u);
  // The ramp's slope is covered.
  size_t ramp = 0, ramp_covered = 0;
  for (size_t t = 0; t < bundle_->targets.size(); ++t) {
    const auto& p = bundle_->targets[t];
    if (bundle_->target_element_names[p.element] != "ramp" || p.normal.z() < 0.5f) continue;
    ++ramp;
    ramp_covered += r->viewpoints.selection.covered_mask[t];
  }
  EXPECT_GT(ramp, 100u);
  EXPECT_GE(static_cast<double>(ramp_covered) / ramp, 0.9);
  // The route starts at the start and reaches every base position, in viewpoint order.
  ASSERT_GT(plan.route_size(), 1);
  EXPECT_NEAR(plan.route(0).x(), plan.start().x(), 1e-4);
  uint32_t last = 0;
  double length = 0;
  for (int i = 1; i < plan.route_size(); ++i) {
    const auto &a = plan.route(i - 1), &b = plan.route(i);
    length += std::sqrt((a.x() - b.x()) * (a.x() - b.x()) + (a.y() - b.y()) * (a.y() - b.y()) +
                        (a.z() - b.z()) * (a.z() - b.z()));
  }
  EXPECT_NEAR(m.path_length_m(), length, 1e-3);
  for (const auto& v : plan.viewpoints()) {
    EXPECT_GT(v.route_index(), last);
    last = v.route_index();
    const auto& p = plan.route(v.route_index());
    EXPECT_LT(std::hypot(p.x() - v.base_position().x(), p.y() - v.base_position().y()), 0.3);
  }
  EXPECT_EQ(last, static_cast<uint32_t>(plan.route_size() - 1));
}

// The mip selector covers the coverage target with a certified count, and the coverage holds on
// targets it was not chosen on: the same building sampled with another seed.
TEST_F(PlanOnArtificial, MipMeetsTheCoverageTargetOnAFreshTargetSample) {
  PlanRequest req = Request();
  req.viewpoints.selection.selector = Selector::kMip;
  req.viewpoints.selection.coverage_target = 0.99;
  req.viewpoints.selection.mip_time_limit_s = 5;
  req.viewpoints.refinement.search_work = 200'000'000;  // the default rounds, smaller searches
  Context ctx;
  auto r = BuildPlan(*bundle_, req, ctx);
  ASSERT_TRUE(r.ok()) << r.status();
  const auto& m = r->plan.metrics();
  EXPECT_GE(m.observable_coverage_ratio(), 0.99);
  EXPECT_GE(m.viewpoint_lower_bound(), 1u);
  EXPECT_LE(m.viewpoint_lower_bound(), m.viewpoint_count());
  EXPECT_EQ(m.viewpoint_count_optimal(), m.viewpoint_lower_bound() == m.viewpoint_count());
  EXPECT_EQ(r->plan.request().selector(), "mip");
  EXPECT_EQ(r->plan.request().refinement_rounds(), 5u);
  EXPECT_EQ(m.refinement_rounds_run(), 5u);
  EXPECT_GT(m.refined_candidate_count(), 0u);
  EXPECT_LT(m.refined_candidate_count(), m.candidate_count());

  // Another target sample of the same building: what the candidates see there, and what the
  // plan's viewpoints see of it.
  v1::ConversionParams p;
  *p.mutable_robot() = *LoadRobotProfile("spot");
  p.set_seed(7);
  Context convert_ctx;
  auto fresh = ConvertModel(testing_util::DataPath("artificial_building.obj"), p, convert_ctx);
  ASSERT_TRUE(fresh.ok()) << fresh.status();
  ASSERT_NE(fresh->targets.size(), bundle_->targets.size());  // really another sample
  Context c2;
  auto rewards = ComputeRewardsOnly(*fresh, req.viewpoints, c2);
  ASSERT_TRUE(rewards.ok()) << rewards.status();
  std::vector<char> observable(fresh->targets.size(), 0);
  for (const auto& v : rewards->rewards.visible) {
    for (uint32_t t : v) observable[t] = 1;
  }
  auto seen = PlanVisibility::Compute(*fresh, r->plan, c2);
  ASSERT_TRUE(seen.ok()) << seen.status();
  size_t n_observable = 0, n_covered = 0;
  for (uint32_t t = 0; t < fresh->targets.size(); ++t) {
    n_observable += observable[t];
    n_covered += observable[t] && (*seen)->cover_count(t) > 0;
  }
  ASSERT_GT(n_observable, 10000u);
  EXPECT_GE(static_cast<double>(n_covered) / n_observable, 0.985)
      << n_covered << " of " << n_observable;
}

// The mission-time objective moves or drops stops only while the coverage target holds, and
// never makes the mission longer than the stop-count objective's plan: with a long scan (120 s)
// the mission time, with a short one (5 s) the route.
TEST_F(PlanOnArtificial, MissionTimeObjectiveKeepsCoverageAndShortensTheMission) {
  for (double scan_s : {120.0, 5.0}) {
    PlanRequest req = Request();
    req.viewpoints.selection.coverage_target = 0.99;
    req.scan_time_s = scan_s;
    req.speed_mps = 1.0;
    Context c1, c2;
    auto stops = BuildPlan(*bundle_, req, c1);
    req.objective = Objective::kMissionTime;
    auto mission = BuildPlan(*bundle_, req, c2);
    ASSERT_TRUE(stops.ok() && mission.ok());
    const auto &a = stops->plan.metrics(), &b = mission->plan.metrics();
    EXPECT_NEAR(a.mission_time_s(), a.path_length_m() + scan_s * a.viewpoint_count(), 1e-6);
    EXPECT_NEAR(b.mission_time_s(), b.path_length_m() + scan_s * b.viewpoint_count(), 1e-6);
    EXPECT_GE(b.observable_coverage_ratio(), 0.99);
    EXPECT_LE(b.viewpoint_count(), a.viewpoint_count());
    EXPECT_LE(b.mission_time_s(), a.mission_time_s() + 1e-6) << "scan " << scan_s;
    if (scan_s < 10) {
      EXPECT_LE(b.path_length_m(), a.path_length_m() + 1e-6);
    }
    EXPECT_EQ(mission->plan.request().objective(), "mission_time");
    EXPECT_DOUBLE_EQ(mission->plan.request().scan_time_s(), scan_s);
  }
}

// A request without a selector gets the fewest stops (mip); one that speaks the paper's rule (a
// minimum reward, or no coverage target) gets its greedy; a named selector is kept.
TEST_F(PlanOnArtificial, UnsetSelectorIsMipUnlessTheRequestAsksForThePapersRule) {
  auto selector_for = [&](const v1::PlanOptions& o) {
    auto r = ToPlanRequest(o, *bundle_);
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() ? r->viewpoints.selection.selector : Selector::kProbabilistic;
  };
  v1::PlanOptions o;
  EXPECT_EQ(selector_for(o), Selector::kMip);
  o.set_min_reward(150);
  EXPECT_EQ(selector_for(o), Selector::kGreedy);
  o.clear_min_reward();
  o.set_coverage_target(0);
  EXPECT_EQ(selector_for(o), Selector::kGreedy);
  o.clear_coverage_target();
  o.set_selector("greedy_no_redundancy");
  o.set_min_reward(150);
  EXPECT_EQ(selector_for(o), Selector::kGreedyNoRedundancy);
  o.set_selector("mip");
  EXPECT_EQ(selector_for(o), Selector::kMip);
}

TEST_F(PlanOnArtificial, JsonRoundTripAndTheContractFields) {
  Context ctx;
  auto r = BuildPlan(*bundle_, Request(), ctx);
  ASSERT_TRUE(r.ok());
  const std::string json = PlanToJson(r->plan);
  v1::Plan back;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json, &back).ok());
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(back, r->plan));
  for (const char* field :
       {"\"project_id\"", "\"start\"", "\"horizontal_fov_deg\"", "\"base_position\"", "\"reward\"",
        "\"route\"", "\"path_length_m\"", "\"coverage_ratio\"", "\"covered_target_count\""}) {
    EXPECT_NE(json.find(field), std::string::npos) << field;
  }
  EXPECT_NE(json.find("\"reward\": 1"), std::string::npos) << "counts are JSON numbers";
}

TEST_F(PlanOnArtificial, SameSeedSamePlan) {
  auto strip = [](v1::Plan p) {
    p.mutable_metrics()->clear_stage_seconds();
    return p.SerializeAsString();
  };
  Context c1, c2, c3;
  auto a = BuildPlan(*bundle_, Request(9), c1), b = BuildPlan(*bundle_, Request(9), c2);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(strip(a->plan), strip(b->plan));
  auto c = BuildPlan(*bundle_, Request(10), c3);
  ASSERT_TRUE(c.ok());
  EXPECT_NE(strip(a->plan), strip(c->plan));
}

TEST_F(PlanOnArtificial, MstSaAndReturnToStart) {
  PlanRequest req = Request();
  req.tsp.solver = TspSolver::kMstSa;
  req.tsp.return_to_start = true;
  Context ctx;
  auto r = BuildPlan(*bundle_, req, ctx);
  ASSERT_TRUE(r.ok()) << r.status();
  const auto& route = r->plan.route();
  EXPECT_NEAR(route[route.size() - 1].x(), r->plan.start().x(), 1e-3);
  EXPECT_EQ(r->plan.request().tsp(), "mst_sa");
}

TEST_F(PlanOnArtificial, BadRequestsAreExplained) {
  Context ctx;
  PlanRequest far = Request();
  far.viewpoints.start = Eigen::Vector3f(8, 4, 6);
  EXPECT_EQ(BuildPlan(*bundle_, far, ctx).status().code(), absl::StatusCode::kInvalidArgument);
  PlanRequest blind = Request();
  blind.viewpoints.sensor.set_max_range_m(0.1);
  EXPECT_EQ(BuildPlan(*bundle_, blind, ctx).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace covplan
