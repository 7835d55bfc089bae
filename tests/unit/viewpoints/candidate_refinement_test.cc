// Candidate refinement (candidate_refinement.h) on the generated building: rings of reachable
// candidates around quick covers' stops, the observable target unchanged, the same result for
// the same request, and never a larger mip cover than the base grid's alone.
#include "core/viewpoints/candidate_refinement.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "core/model/profile_loader.h"
#include "core/viewpoints/viewpoint_stage.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

class RefinementOnArtificial : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    bundle_ = &testing_util::ArtificialBundle();
    Context ctx;
    auto base = ComputeRewardsOnly(*bundle_, Request(), ctx);
    ASSERT_TRUE(base.ok()) << base.status();
    base_ = new ViewpointResult(std::move(*base));
  }
  static void TearDownTestSuite() {
    delete base_;
    base_ = nullptr;
  }
  static ViewpointRequest Request() {
    ViewpointRequest r;
    r.sensor = *LoadSensorProfile("vlp16");
    r.start = Eigen::Vector3f(1.5f, 1.5f, 0);
    r.seed = 3;
    r.selection.selector = Selector::kMip;
    r.selection.coverage_target = 0.99;
    r.selection.mip_time_limit_s = 5;
    r.refinement.rounds = 2;
    r.refinement.search_work = 200'000'000;  // a test's budget: the same code, smaller searches
    r.selection.search_work = 1'000'000'000;
    return r;
  }
  static const ModelBundle* bundle_;
  static const ViewpointResult* base_;
};
const ModelBundle* RefinementOnArtificial::bundle_ = nullptr;
const ViewpointResult* RefinementOnArtificial::base_ = nullptr;

TEST_F(RefinementOnArtificial, AddsReachableCandidatesAndKeepsTheObservableTarget) {
  ASSERT_NE(base_, nullptr);
  const ViewpointRequest req = Request();
  ViewpointResult r = *base_;
  Context ctx;
  auto report = RefineCandidates(*bundle_, req, req.refinement, r, ctx);
  ASSERT_TRUE(report.ok()) << report.status();
  const size_t before = base_->candidates.candidates.size();
  const size_t after = r.candidates.candidates.size();
  EXPECT_EQ(report->base_candidates, before);
  ASSERT_EQ(report->added.size(), 2u);
  ASSERT_EQ(report->cover.size(), 2u);
  ASSERT_GT(after, before);
  EXPECT_EQ(after - before, report->total_added());
  EXPECT_FALSE(report->size_limited);
  EXPECT_EQ(r.rewards.visible.size(), after);
  EXPECT_EQ(r.candidates.position_count, after);  // one yaw per position (360-degree lidar)

  // The observable target is what the base grid sees, and nothing else.
  const std::vector<char> seen_before = base_->rewards.visible.Seen(bundle_->targets.size());
  EXPECT_EQ(r.rewards.visible.Seen(bundle_->targets.size()), seen_before);
  EXPECT_EQ(report->base_observable,
            static_cast<size_t>(std::count(seen_before.begin(), seen_before.end(), 1)));

  // New candidates: on the floor reachable from the start, numbered on from the base grid, no
  // two closer than half the last ring's radius, and most see something.
  const double last_ring_m = req.candidates.spacing_m * 0.6 * 0.6;
  size_t seeing = 0;
  for (size_t c = before; c < after; ++c) {
    const Candidate& k = r.candidates.candidates[c];
    EXPECT_TRUE(std::binary_search(r.reachable.begin(), r.reachable.end(), k.polygon));
    EXPECT_EQ(k.position_index, c);
    for (size_t d = 0; d < c; ++d) {
      const auto delta = r.candidates.candidates[d].base.position - k.base.position;
      if (std::abs(delta.z()) < 1.0f) {
        ASSERT_GE(delta.head<2>().norm(), 0.5 * last_ring_m - 1e-4) << c << " and " << d;
      }
    }
    seeing += !r.rewards.visible[c].empty();
  }
  EXPECT_GT(seeing, (after - before) / 2);

  // The same request, the same candidates and sets.
  ViewpointResult again = *base_;
  Context ctx2;
  ASSERT_TRUE(RefineCandidates(*bundle_, req, req.refinement, again, ctx2).ok());
  ASSERT_EQ(again.candidates.candidates.size(), after);
  for (size_t c = before; c < after; ++c) {
    EXPECT_EQ(again.candidates.candidates[c].base.position,
              r.candidates.candidates[c].base.position);
  }
  EXPECT_EQ(again.rewards.visible.ToLists(), r.rewards.visible.ToLists());
}

// The grid alone is solved to a proven optimum here, so a selection that may also use the
// refined candidates cannot need more stops; both count on the same observable target.
TEST_F(RefinementOnArtificial, NeverMoreStopsThanTheGridAlone) {
  ASSERT_NE(base_, nullptr);
  ViewpointRequest with = Request(), without = Request();
  without.refinement.rounds = 0;
  without.selection.mip_time_limit_s = 30;  // CBC's proof (about 4 s on an idle core)
  ViewpointResult a = *base_, b = *base_;
  Context c1, c2;
  ASSERT_TRUE(SelectOnly(*bundle_, with, a, c1).ok());
  ASSERT_TRUE(SelectOnly(*bundle_, without, b, c2).ok());
  ASSERT_TRUE(b.selection.proven_optimal)
      << b.selection.chosen.size() << " stops, at least " << b.selection.lower_bound;
  EXPECT_EQ(b.candidates.candidates.size(), base_->candidates.candidates.size());
  EXPECT_EQ(b.refined_candidates, 0u);
  EXPECT_EQ(a.refined_candidates, a.candidates.candidates.size() - b.candidates.candidates.size());
  EXPECT_EQ(a.refinement_rounds_run, 2);
  EXPECT_GT(a.refined_candidates, 0u);
  EXPECT_LE(a.selection.chosen.size(), b.selection.chosen.size());
  const auto seen = base_->rewards.visible.Seen(bundle_->targets.size());
  const size_t observable = static_cast<size_t>(std::count(seen.begin(), seen.end(), 1));
  for (const Selection* s : {&a.selection, &b.selection}) {
    EXPECT_EQ(s->covered + s->below_min_reward, observable);
    EXPECT_GE(static_cast<double>(s->covered), 0.99 * static_cast<double>(observable));
  }
}

// The near miss's rings come after the quick cover's (one here): without it a round adds a prefix
// of what it adds with it.
TEST_F(RefinementOnArtificial, TheNearMissAddsRingsAfterTheCovers) {
  ASSERT_NE(base_, nullptr);
  ViewpointRequest with = Request(), without = Request();
  with.refinement.rounds = without.refinement.rounds = 1;
  with.refinement.covers = without.refinement.covers = 1;
  without.refinement.near_miss = false;
  ViewpointResult a = *base_, b = *base_;
  Context c1, c2;
  auto ra = RefineCandidates(*bundle_, with, with.refinement, a, c1);
  auto rb = RefineCandidates(*bundle_, without, without.refinement, b, c2);
  ASSERT_TRUE(ra.ok() && rb.ok());
  ASSERT_GT(ra->total_added(), rb->total_added());
  EXPECT_GT(rb->total_added(), 0u);
  const size_t before = base_->candidates.candidates.size();
  for (size_t c = before; c < b.candidates.candidates.size(); ++c) {
    EXPECT_EQ(a.candidates.candidates[c].base.position, b.candidates.candidates[c].base.position);
  }
}

// Other selectors leave the grid as it is.
TEST_F(RefinementOnArtificial, OnlyTheMipSelectorRefines) {
  ASSERT_NE(base_, nullptr);
  ViewpointRequest req = Request();
  req.selection.selector = Selector::kGreedy;
  ViewpointResult r = *base_;
  Context ctx;
  ASSERT_TRUE(SelectOnly(*bundle_, req, r, ctx).ok());
  EXPECT_EQ(r.candidates.candidates.size(), base_->candidates.candidates.size());
  EXPECT_EQ(r.rewards.visible.size(), base_->rewards.visible.size());
  EXPECT_EQ(r.refined_candidates, 0u);
}

// With several yaws per position (overlap factor 2 on a 360-degree lidar: 2), every added
// position gets all of them, numbered like the grid's.
TEST_F(RefinementOnArtificial, AddedPositionsGetEveryYaw) {
  ViewpointRequest req = Request();
  req.candidates.overlap_factor = 2;
  Context ctx;
  auto base = ComputeRewardsOnly(*bundle_, req, ctx);
  ASSERT_TRUE(base.ok()) << base.status();
  const size_t yaws = base->candidates.candidates.size() / base->candidates.position_count;
  ASSERT_EQ(yaws, 2u);
  ViewpointResult r = *base;
  req.refinement.rounds = 1;
  auto report = RefineCandidates(*bundle_, req, req.refinement, r, ctx);
  ASSERT_TRUE(report.ok()) << report.status();
  ASSERT_GT(report->total_added(), 0u);
  EXPECT_EQ(report->total_added() % yaws, 0u);
  EXPECT_EQ(r.candidates.candidates.size(), r.candidates.position_count * yaws);
  for (size_t c = base->candidates.candidates.size(); c < r.candidates.candidates.size(); ++c) {
    const Candidate& k = r.candidates.candidates[c];
    EXPECT_EQ(k.position_index, c / yaws);
    EXPECT_EQ(k.base.position, r.candidates.candidates[c - c % yaws].base.position);
  }
}

// The size guards: no more than max_added candidates, and no round once the program's input
// reaches max_nonzeros.
TEST_F(RefinementOnArtificial, StopsAtItsSizeGuards) {
  ASSERT_NE(base_, nullptr);
  // Refines a copy of the base grid with `change` made to the options.
  auto refine = [&](auto change, ViewpointResult& r) {
    ViewpointRequest req = Request();
    change(req.refinement);
    r = *base_;
    Context ctx;
    return RefineCandidates(*bundle_, req, req.refinement, r, ctx);
  };
  const size_t grid = base_->candidates.candidates.size();
  ViewpointResult r;
  auto capped = refine([](RefinementOptions& o) { o.max_added = 5; }, r);
  ASSERT_TRUE(capped.ok()) << capped.status();
  EXPECT_EQ(capped->total_added(), 5u);
  EXPECT_EQ(r.candidates.candidates.size(), grid + 5);
  EXPECT_TRUE(capped->size_limited);

  auto too_big = refine([](RefinementOptions& o) { o.max_nonzeros = 1; }, r);
  ASSERT_TRUE(too_big.ok()) << too_big.status();
  EXPECT_TRUE(too_big->added.empty());
  EXPECT_TRUE(too_big->size_limited);
  EXPECT_EQ(r.candidates.candidates.size(), grid);

  EXPECT_EQ(refine([](RefinementOptions& o) { o.ring_share = 1.5; }, r).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST_F(RefinementOnArtificial, OffWithoutACoverageTargetOrRounds) {
  ASSERT_NE(base_, nullptr);
  for (int variant = 0; variant < 2; ++variant) {
    ViewpointRequest req = Request();
    if (variant == 0) req.selection.coverage_target = 0;
    if (variant == 1) req.refinement.rounds = 0;
    ViewpointResult r = *base_;
    Context ctx;
    auto report = RefineCandidates(*bundle_, req, req.refinement, r, ctx);
    ASSERT_TRUE(report.ok());
    EXPECT_TRUE(report->added.empty());
    EXPECT_EQ(r.candidates.candidates.size(), base_->candidates.candidates.size());
  }
}

}  // namespace
}  // namespace covplan
