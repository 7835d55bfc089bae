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
  ASSERT_GT(after, before);
  size_t added = 0;
  for (size_t a : report->added) added += a;
  EXPECT_EQ(after - before, added);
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

TEST_F(RefinementOnArtificial, NeverMoreStopsThanTheGridAlone) {
  ASSERT_NE(base_, nullptr);
  ViewpointRequest with = Request(), without = Request();
  without.refinement.rounds = 0;
  ViewpointResult a = *base_, b = *base_;
  Context c1, c2;
  ASSERT_TRUE(SelectOnly(*bundle_, with, a, c1).ok());
  ASSERT_TRUE(SelectOnly(*bundle_, without, b, c2).ok());
  EXPECT_GT(a.candidates.candidates.size(), b.candidates.candidates.size());
  EXPECT_LE(a.selection.chosen.size(), b.selection.chosen.size());
  // Both at the target, counted on the same observable target.
  const size_t observable = [&] {
    const auto seen = base_->rewards.visible.Seen(bundle_->targets.size());
    return static_cast<size_t>(std::count(seen.begin(), seen.end(), 1));
  }();
  EXPECT_GE(a.selection.covered, static_cast<size_t>(0.99 * observable));
  EXPECT_GE(b.selection.covered, static_cast<size_t>(0.99 * observable));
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
