#include "core/viewpoints/set_cover.h"

#include <gtest/gtest.h>

#include <random>

namespace covplan {
namespace {

// The original implementation's test instance: targets 1..10 (ids 0..9), five candidates.
const std::vector<std::vector<uint32_t>> kInstance = {
    {0, 1, 2}, {1, 2, 3, 4}, {3, 4, 5}, {7, 8}, {2, 7}};

Selection Select(const std::vector<std::vector<uint32_t>>& visible, size_t targets,
                 SelectionOptions o) {
  Context ctx;
  auto s = SelectViewpoints(visible, targets, o, ctx);
  EXPECT_TRUE(s.ok()) << s.status();
  return s.ok() ? *s : Selection();
}

TEST(SetCover, GreedyOnTheHandMadeInstance) {
  SelectionOptions o;
  o.min_reward = 1;
  const Selection s = Select(kInstance, 10, o);
  EXPECT_EQ(s.chosen, (std::vector<uint32_t>{1, 3, 0, 2}));  // ties: lower index first
  EXPECT_EQ(s.rewards, (std::vector<uint32_t>{4, 2, 1, 1}));
  EXPECT_EQ(s.covered, 8u);
  EXPECT_EQ(s.unseen, 2u);  // targets 7 and 10 (ids 6, 9): no candidate sees them
  EXPECT_EQ(s.below_min_reward, 0u);
  o.min_reward = 2;  // stops before the single-target picks
  const Selection s2 = Select(kInstance, 10, o);
  EXPECT_EQ(s2.chosen, (std::vector<uint32_t>{1, 3}));
  EXPECT_EQ(s2.below_min_reward, 2u);  // targets 1 and 6 are seen, but only for a gain of 1
}

// The coverage target tops the selection up past min_reward, for every selector, until the
// share of what some candidate sees is reached: 8 targets are observable here.
TEST(SetCover, CoverageTargetAddsViewpointsPastTheMinimumReward) {
  SelectionOptions o;
  o.min_reward = 2;         // alone: {1, 3}, 6 of the 8 observable targets
  o.coverage_target = 0.8;  // 7 of 8: one more viewpoint
  Selection s = Select(kInstance, 10, o);
  EXPECT_EQ(s.chosen, (std::vector<uint32_t>{1, 3, 0}));
  EXPECT_EQ(s.rewards, (std::vector<uint32_t>{4, 2, 1}));
  EXPECT_EQ(s.covered, 7u);
  EXPECT_EQ(s.below_min_reward, 1u);
  o.coverage_target = 1.0;
  s = Select(kInstance, 10, o);
  EXPECT_EQ(s.covered, 8u);
  EXPECT_EQ(s.unseen, 2u);  // never reachable: no candidate sees them
  for (Selector sel : {Selector::kGreedyNoRedundancy, Selector::kProbabilistic}) {
    o.selector = sel;
    o.max_lost = 1;
    EXPECT_EQ(Select(kInstance, 10, o).covered, 8u) << SelectorName(sel);
  }
  // A candidate that has nothing left to add does not end the top-up while another has.
  SelectionOptions none;
  none.min_reward = 5;  // the greedy picks nothing
  none.coverage_target = 1.0;
  const Selection all = Select({{0, 1}, {0, 1}, {2}}, 3, none);
  EXPECT_EQ(all.chosen, (std::vector<uint32_t>{0, 2}));
  EXPECT_EQ(all.covered, 3u);
  o.selector = Selector::kGreedy;
  o.coverage_target = 0.5;  // already met: nothing added
  EXPECT_EQ(Select(kInstance, 10, o).chosen, (std::vector<uint32_t>{1, 3}));
}

TEST(SetCover, NoRedundancyDropsTheCoveredViewpoint) {
  SelectionOptions o;
  o.selector = Selector::kGreedyNoRedundancy;
  o.min_reward = 1;
  o.max_lost = 0;
  const Selection s = Select(kInstance, 10, o);
  // Candidate 1 ({2,3,4,5}) is covered by 0 and 2 once both are picked, and is dropped.
  std::vector<uint32_t> chosen = s.chosen;
  std::sort(chosen.begin(), chosen.end());
  EXPECT_EQ(chosen, (std::vector<uint32_t>{0, 2, 3}));
  EXPECT_EQ(s.covered, 8u);
  o.max_lost = 1;  // the original's test case: max_lost must stay below min_reward
  Context ctx;
  const auto bad = SelectViewpoints(kInstance, 10, o, ctx);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
}

// Eager greedy (recompute every gain every step), the reference for the lazy one.
std::vector<uint32_t> EagerGreedy(const std::vector<std::vector<uint32_t>>& visible, size_t targets,
                                  uint32_t min_reward) {
  std::vector<char> covered(targets, 0), used(visible.size(), 0);
  std::vector<uint32_t> chosen;
  for (;;) {
    int64_t best = -1;
    uint32_t best_gain = 0;
    for (uint32_t c = 0; c < visible.size(); ++c) {
      if (used[c]) continue;
      uint32_t g = 0;
      for (uint32_t t : visible[c]) g += !covered[t];
      if (g > best_gain) {
        best_gain = g;
        best = c;
      }
    }
    if (best < 0 || best_gain < min_reward) break;
    used[best] = 1;
    chosen.push_back(static_cast<uint32_t>(best));
    for (uint32_t t : visible[best]) covered[t] = 1;
  }
  return chosen;
}

std::vector<std::vector<uint32_t>> RandomInstance(std::mt19937& rng, size_t candidates,
                                                  size_t targets) {
  std::vector<std::vector<uint32_t>> v(candidates);
  std::uniform_int_distribution<size_t> count(0, targets / 3);
  for (auto& set : v) {
    std::vector<uint32_t> all(targets);
    for (uint32_t t = 0; t < targets; ++t) all[t] = t;
    std::shuffle(all.begin(), all.end(), rng);
    set.assign(all.begin(), all.begin() + count(rng));
    std::sort(set.begin(), set.end());
  }
  return v;
}

TEST(SetCover, LazyGreedyEqualsEagerGreedy) {
  std::mt19937 rng(17);
  for (int trial = 0; trial < 50; ++trial) {
    const auto v = RandomInstance(rng, 40, 300);
    SelectionOptions o;
    o.min_reward = 1 + trial % 5;
    EXPECT_EQ(Select(v, 300, o).chosen, EagerGreedy(v, 300, o.min_reward)) << "trial " << trial;
  }
}

// The exact minimum cover by brute force over subsets, for the greedy's gap.
size_t ExactCoverSize(const std::vector<std::vector<uint32_t>>& v, size_t targets) {
  std::vector<uint64_t> masks(v.size(), 0);
  uint64_t coverable = 0;
  for (size_t c = 0; c < v.size(); ++c) {
    for (uint32_t t : v[c]) masks[c] |= uint64_t{1} << t;
    coverable |= masks[c];
  }
  size_t best = v.size();
  for (uint64_t subset = 0; subset < (uint64_t{1} << v.size()); ++subset) {
    const size_t size = static_cast<size_t>(__builtin_popcountll(subset));
    if (size >= best) continue;
    uint64_t m = 0;
    for (size_t c = 0; c < v.size(); ++c) {
      if (subset >> c & 1) m |= masks[c];
    }
    if (m == coverable) best = size;
  }
  (void)targets;
  return best;
}

TEST(SetCover, GreedyGapToExactOnSmallInstances) {
  std::mt19937 rng(23);
  size_t greedy_total = 0, exact_total = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const auto v = RandomInstance(rng, 14, 40);
    SelectionOptions o;
    o.min_reward = 1;
    const size_t greedy = Select(v, 40, o).chosen.size();
    const size_t exact = ExactCoverSize(v, 40);
    EXPECT_GE(greedy, exact);
    // The greedy's bound for sets of at most 13 elements: H(13) < 3.2 times the optimum.
    EXPECT_LE(greedy, static_cast<size_t>(3.2 * exact) + 1);
    greedy_total += greedy;
    exact_total += exact;
  }
  RecordProperty("greedy_viewpoints", static_cast<int>(greedy_total));
  RecordProperty("exact_viewpoints", static_cast<int>(exact_total));
  EXPECT_LE(greedy_total, exact_total * 13 / 10);  // within 30 % overall on these instances
}

TEST(SetCover, ProbabilisticIsReproducibleAndNeverWorseThanItsRuns) {
  std::mt19937 rng(29);
  const auto v = RandomInstance(rng, 60, 400);
  SelectionOptions o;
  o.selector = Selector::kProbabilistic;
  o.min_reward = 3;
  o.repetitions = 40;
  o.seed = 7;
  const Selection a = Select(v, 400, o), b = Select(v, 400, o);
  EXPECT_EQ(a.chosen, b.chosen);
  o.repetitions = 1;  // a single run of the 40 (seed 7 + 0) is never better than the best
  const Selection one = Select(v, 400, o);
  EXPECT_LE(a.chosen.size(), one.chosen.size());
  o.lambda = 0;
  Context ctx;
  EXPECT_EQ(SelectViewpoints(v, 400, o, ctx).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(SetCover, ParseSelector) {
  EXPECT_EQ(*ParseSelector("greedy"), Selector::kGreedy);
  EXPECT_EQ(*ParseSelector("greedy_no_redundancy"), Selector::kGreedyNoRedundancy);
  EXPECT_EQ(*ParseSelector("probabilistic"), Selector::kProbabilistic);
  EXPECT_FALSE(ParseSelector("best").ok());
}

}  // namespace
}  // namespace covplan
