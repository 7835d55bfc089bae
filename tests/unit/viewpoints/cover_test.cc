// The mip selector's parts: grouping, local search, the iterated search, the max-coverage
// search and its descent, CBC, each against brute force on small random instances.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <random>
#include <thread>

#include "core/viewpoints/cover_instance.h"
#include "core/viewpoints/cover_iterated_search.h"
#include "core/viewpoints/cover_local_search.h"
#include "core/viewpoints/cover_max_coverage.h"
#include "core/viewpoints/cover_mip.h"
#include "core/viewpoints/set_cover.h"

namespace covplan {
namespace {

using Visible = std::vector<std::vector<uint32_t>>;

// Candidates that each see a random disc of targets on a line (like viewpoints along a
// corridor), plus a few random extra targets: overlapping sets with many repeated patterns.
Visible RandomInstance(uint32_t candidates, uint32_t targets, uint64_t seed) {
  std::mt19937_64 rng(seed);
  Visible v(candidates);
  for (uint32_t c = 0; c < candidates; ++c) {
    const uint32_t centre = static_cast<uint32_t>(rng() % targets);
    const uint32_t radius = 2 + static_cast<uint32_t>(rng() % (targets / 4));
    for (uint32_t t = 0; t < targets; ++t) {
      const uint32_t d = t > centre ? t - centre : centre - t;
      if (d <= radius || rng() % 20 == 0) v[c].push_back(t);
    }
  }
  return v;
}

uint64_t Covered(const Visible& v, size_t targets, uint64_t mask) {
  std::vector<char> seen(targets, 0);
  uint64_t n = 0;
  for (uint32_t c = 0; c < v.size(); ++c) {
    if (!(mask >> c & 1)) continue;
    for (uint32_t t : v[c]) n += !seen[t]++;
  }
  return n;
}

// The fewest candidates covering `required` targets, by trying every subset.
int BruteForceMinimum(const Visible& v, size_t targets, uint64_t required) {
  int best = -1;
  for (uint64_t mask = 0; mask < (uint64_t{1} << v.size()); ++mask) {
    const int k = std::popcount(mask);
    if (best >= 0 && k >= best) continue;
    if (Covered(v, targets, mask) >= required) best = k;
  }
  return best;
}

// The 100 small instances the solvers are checked on against brute force: 25 random ones at
// four coverage shares. fn(visible, instance, required, brute-force minimum, seed).
template <typename Fn>
int ForEachSmallInstance(Fn fn) {
  int instances = 0;
  for (uint64_t seed = 1; seed <= 25; ++seed) {
    const Visible v = RandomInstance(18, 70, seed);
    const CoverInstance in = BuildCoverInstance(v, 70);
    for (double f : {0.7, 0.9, 0.99, 1.0}) {
      const uint64_t required = RequiredWeight(in, f);
      fn(v, in, required, BruteForceMinimum(v, 70, required), seed);
      ++instances;
    }
  }
  return instances;
}

uint64_t MaskOf(const std::vector<uint32_t>& chosen) {
  uint64_t m = 0;
  for (uint32_t c : chosen) m |= uint64_t{1} << c;
  return m;
}

TEST(CoverInstance, GroupsTargetsSeenByTheSameCandidates) {
  // Targets 0 and 1 are seen by {0, 1}, 2 by {1}, 3 by nobody, 4 by {0, 1} again.
  const Visible v = {{0, 1, 4}, {0, 1, 2, 4}};
  const CoverInstance in = BuildCoverInstance(v, 5);
  ASSERT_EQ(in.group_count(), 2u);
  EXPECT_EQ(in.observable_weight, 4u);
  EXPECT_EQ(in.group_weight, (std::vector<uint32_t>{3, 1}));  // numbered by their first target
  EXPECT_EQ(in.target_group, (std::vector<uint32_t>{0, 0, 1, CoverInstance::kNoGroup, 0}));
  EXPECT_EQ(in.group_candidates, (std::vector<uint32_t>{0, 1, 1}));
  EXPECT_EQ(in.candidate_groups, (std::vector<uint32_t>{0, 0, 1}));
  EXPECT_EQ(RequiredWeight(in, 0.75), 3u);
  EXPECT_EQ(RequiredWeight(in, 0.76), 4u);  // ceil
  EXPECT_EQ(CoveredWeight(in, {0}), 3u);
  EXPECT_EQ(CoveredWeight(in, {0, 1}), 4u);
}

TEST(CoverLocalSearch, KeepsCoverageAndNeverAddsViewpoints) {
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const Visible v = RandomInstance(16, 60, seed);
    const CoverInstance in = BuildCoverInstance(v, 60);
    for (double f : {0.8, 0.95, 1.0}) {
      const uint64_t required = RequiredWeight(in, f);
      const auto greedy = GreedyCover(in, required, {});
      ASSERT_GE(CoveredWeight(in, greedy), required);
      const auto improved = ImproveCover(in, required, greedy);
      EXPECT_GE(CoveredWeight(in, improved), required) << "seed " << seed << " f " << f;
      EXPECT_LE(improved.size(), greedy.size());
      EXPECT_GE(static_cast<int>(improved.size()), BruteForceMinimum(v, 60, required));
    }
  }
}

// Two overlapping candidates that together see what a third sees alone: the swap finds the
// third (no single one of the two is redundant).
TEST(CoverLocalSearch, SwapsTwoViewpointsForOne) {
  const Visible v = {{0, 1, 2, 3, 4}, {0, 1, 4}, {2, 3, 4}, {5, 6}};
  const CoverInstance in = BuildCoverInstance(v, 7);
  const auto improved = ImproveCover(in, 7, {1, 2, 3});
  EXPECT_EQ(improved, (std::vector<uint32_t>{0, 3}));
}

// The iterated search keeps the cover, never grows it, and reaches brute force's minimum on
// nearly every instance, more often than the deterministic local search alone.
TEST(CoverIteratedSearch, KeepsCoverageAndReachesTheMinimum) {
  int at_minimum = 0, local_at_minimum = 0;
  const int instances = ForEachSmallInstance(
      [&](const Visible& v, const CoverInstance& in, uint64_t required, int brute, uint64_t seed) {
        const auto local = ImproveCover(in, required, GreedyCover(in, required, {}));
        IteratedSearchOptions o;
        o.seed = seed;
        o.max_iterations = 300;
        o.max_idle_iterations = 0;
        const IteratedSearchResult r = IteratedCoverSearch(in, required, local, o);
        ASSERT_GE(Covered(v, 70, MaskOf(r.chosen)), required)
            << "seed " << seed << " required " << required;
        EXPECT_LE(r.chosen.size(), local.size());
        EXPECT_GE(static_cast<int>(r.chosen.size()), brute);
        EXPECT_TRUE(std::is_sorted(r.chosen.begin(), r.chosen.end()));
        EXPECT_EQ(r.iterations, 300);
        EXPECT_FALSE(r.time_limited);
        at_minimum += static_cast<int>(r.chosen.size()) == brute;
        local_at_minimum += static_cast<int>(local.size()) == brute;
      });
  EXPECT_EQ(instances, 100);
  EXPECT_GE(at_minimum, 95);
  EXPECT_GT(at_minimum, local_at_minimum);
}

TEST(CoverIteratedSearch, TheSeedAndTheWorkBudgetFixTheAnswer) {
  const Visible v = RandomInstance(60, 400, 11);
  const CoverInstance in = BuildCoverInstance(v, 400);
  const uint64_t required = RequiredWeight(in, 0.99);
  const auto start = GreedyCover(in, required, {});
  IteratedSearchOptions o;
  o.seed = 5;
  o.max_work = 2'000'000;
  const IteratedSearchResult a = IteratedCoverSearch(in, required, start, o);
  const IteratedSearchResult b = IteratedCoverSearch(in, required, start, o);
  EXPECT_EQ(a.chosen, b.chosen);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.work, b.work);
  EXPECT_GE(a.work, o.max_work);  // stops at the first iteration past the budget
  EXPECT_LT(a.iterations, o.max_iterations);
  o.max_work = 1;
  const IteratedSearchResult one = IteratedCoverSearch(in, required, start, o);
  EXPECT_EQ(one.iterations, 1);
}

TEST(CoverIteratedSearch, EndsAfterIdleIterations) {
  const Visible v = RandomInstance(12, 50, 4);
  const CoverInstance in = BuildCoverInstance(v, 50);
  const uint64_t required = RequiredWeight(in, 1.0);
  IteratedSearchOptions o;
  o.max_idle_iterations = 50;
  const IteratedSearchResult r =
      IteratedCoverSearch(in, required, GreedyCover(in, required, {}), o);
  EXPECT_LE(r.iterations, 50 * (r.improvements + 1));
  EXPECT_GE(r.iterations, 50);
}

// Nothing required: every stop is redundant, and the search ends with none left to move.
TEST(CoverIteratedSearch, NothingRequiredEndsEmpty) {
  const Visible v = RandomInstance(12, 50, 6);
  const CoverInstance in = BuildCoverInstance(v, 50);
  const IteratedSearchResult r = IteratedCoverSearch(in, 0, {0, 3, 5}, {});
  EXPECT_TRUE(r.chosen.empty());
  EXPECT_EQ(r.iterations, 1);
}

TEST(CoverIteratedSearch, AStartThatDoesNotCoverComesBackAsItIs) {
  const Visible v = {{0, 1}, {2, 3}, {1, 2}};
  const CoverInstance in = BuildCoverInstance(v, 4);
  const IteratedSearchResult r = IteratedCoverSearch(in, 4, {2, 0, 2}, {});
  EXPECT_EQ(r.chosen, (std::vector<uint32_t>{0, 2}));
  EXPECT_EQ(r.iterations, 0);
}

TEST(CoverIteratedSearch, ACancelledSearchKeepsItsStart) {
  const Visible v = RandomInstance(30, 200, 3);
  const CoverInstance in = BuildCoverInstance(v, 200);
  const auto start = GreedyCover(in, in.observable_weight, {});
  std::atomic<bool> cancel{true};
  IteratedSearchOptions o;
  o.cancel = &cancel;
  const IteratedSearchResult r = IteratedCoverSearch(in, in.observable_weight, start, o);
  EXPECT_TRUE(r.cancelled);
  auto sorted = start;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(r.chosen, sorted);
}

// The most targets `k` candidates cover, by trying every subset of k.
uint64_t BruteForceMaximum(const Visible& v, size_t targets, int k) {
  uint64_t best = 0;
  for (uint64_t mask = 0; mask < (uint64_t{1} << v.size()); ++mask) {
    if (std::popcount(mask) == k) best = std::max(best, Covered(v, targets, mask));
  }
  return best;
}

// k stops from a greedy cover: what they cover is counted right, never more than brute force's
// maximum, reached on nearly every instance, and the restarts only ever add.
TEST(CoverMaxCoverage, ReachesBruteForceMaximum) {
  int instances = 0, at_maximum = 0, swaps_at_maximum = 0, restarts_helped = 0;
  for (uint64_t seed = 1; seed <= 25; ++seed) {
    const Visible v = RandomInstance(18, 70, seed);
    const CoverInstance in = BuildCoverInstance(v, 70);
    const auto start = GreedyCover(in, in.observable_weight, {});
    for (int k = 1; k < static_cast<int>(start.size()); ++k) {
      ++instances;
      const uint64_t brute = BruteForceMaximum(v, 70, k);
      MaxCoverageOptions o;
      o.seed = seed;
      o.max_work = 0;
      const MaxCoverageResult r = MaxCoverageSelection(in, start, k, o);
      ASSERT_EQ(static_cast<int>(r.chosen.size()), k);
      EXPECT_TRUE(std::is_sorted(r.chosen.begin(), r.chosen.end()));
      EXPECT_EQ(r.covered, Covered(v, 70, MaskOf(r.chosen)));
      EXPECT_LE(r.covered, brute);
      o.restarts = 0;
      const MaxCoverageResult swaps = MaxCoverageSelection(in, start, k, o);
      EXPECT_GE(r.covered, swaps.covered) << "seed " << seed << " k " << k;
      at_maximum += r.covered == brute;
      swaps_at_maximum += swaps.covered == brute;
      restarts_helped += r.covered > swaps.covered;
    }
  }
  EXPECT_GE(instances, 60);
  EXPECT_GE(at_maximum, instances - 2);
  EXPECT_GT(restarts_helped, 0);
  EXPECT_GT(at_maximum, swaps_at_maximum);
}

// Dropping the stop with the least own weight leaves {0, 1}; the swap of 1 for 3 covers all.
TEST(CoverMaxCoverage, SwapsAfterTheDrop) {
  const Visible v = {{0, 1, 2, 3, 4}, {5, 6, 7}, {8, 9}, {5, 6, 7, 8, 9}};
  const CoverInstance in = BuildCoverInstance(v, 10);
  MaxCoverageOptions o;
  o.restarts = 0;
  const MaxCoverageResult r = MaxCoverageSelection(in, {0, 1, 2}, 2, o);
  EXPECT_EQ(r.chosen, (std::vector<uint32_t>{0, 3}));
  EXPECT_EQ(r.covered, 10u);
}

TEST(CoverMaxCoverage, TheSeedAndTheWorkBudgetFixTheAnswer) {
  const Visible v = RandomInstance(60, 400, 11);
  const CoverInstance in = BuildCoverInstance(v, 400);
  const auto start = GreedyCover(in, in.observable_weight, {});
  MaxCoverageOptions o;
  o.seed = 3;
  o.restarts = 1000;
  o.max_work = 300'000;
  const MaxCoverageResult a = MaxCoverageSelection(in, start, start.size() / 2, o);
  const MaxCoverageResult b = MaxCoverageSelection(in, start, start.size() / 2, o);
  EXPECT_EQ(a.chosen, b.chosen);
  EXPECT_EQ(a.work, b.work);
  EXPECT_GE(a.work, o.max_work);
  EXPECT_LT(a.work, 2 * o.max_work);  // checked between swaps: one swap past it at most
  EXPECT_FALSE(a.time_limited);
}

// The descent never grows the cover and keeps it a cover; its near miss is one stop smaller
// and short; it reaches brute force's minimum on nearly every instance.
TEST(CoverMaxCoverage, DescentKeepsACoverAndEndsAtANearMiss) {
  int at_minimum = 0, greedy_at_minimum = 0;
  const int instances = ForEachSmallInstance(
      [&](const Visible& v, const CoverInstance& in, uint64_t required, int brute, uint64_t seed) {
        const auto greedy = GreedyCover(in, required, {});
        MaxCoverageOptions o;
        o.seed = seed;
        const CoverDescent d = DescendByMaxCoverage(in, required, greedy, o);
        ASSERT_GE(Covered(v, 70, MaskOf(d.cover)), required) << "seed " << seed;
        EXPECT_TRUE(std::is_sorted(d.cover.begin(), d.cover.end()));
        EXPECT_EQ(d.cover.size() + d.steps, greedy.size());
        EXPECT_GE(static_cast<int>(d.cover.size()), brute);
        ASSERT_FALSE(d.cover.empty());
        EXPECT_EQ(d.near_miss.size(), d.cover.size() - 1);
        EXPECT_LT(d.near_miss_covered, required);
        EXPECT_EQ(d.near_miss_covered, Covered(v, 70, MaskOf(d.near_miss)));
        EXPECT_FALSE(d.time_limited);
        at_minimum += static_cast<int>(d.cover.size()) == brute;
        greedy_at_minimum += static_cast<int>(greedy.size()) == brute;
      });
  EXPECT_EQ(instances, 100);
  EXPECT_GE(at_minimum, 95);
  EXPECT_GT(at_minimum, greedy_at_minimum);
}

TEST(CoverMaxCoverage, DescentOfAStartThatDoesNotCover) {
  const Visible v = {{0, 1}, {2, 3}, {1, 2}};
  const CoverInstance in = BuildCoverInstance(v, 4);
  const CoverDescent d = DescendByMaxCoverage(in, 4, {2, 0, 2}, {});
  EXPECT_EQ(d.cover, (std::vector<uint32_t>{0, 2}));
  EXPECT_TRUE(d.near_miss.empty());
  EXPECT_EQ(d.steps, 0);
}

// Stopped by a cancel, by its work budget or by its time limit, the descent still returns a
// cover, no larger than its start; only the time limit says time_limited.
TEST(CoverMaxCoverage, AStoppedDescentKeepsACover) {
  const Visible v = RandomInstance(60, 400, 3);
  const CoverInstance in = BuildCoverInstance(v, 400);
  const uint64_t required = RequiredWeight(in, 0.95);
  const auto start = GreedyCover(in, required, {});
  MaxCoverageOptions o;
  o.max_work = 0;
  const CoverDescent whole = DescendByMaxCoverage(in, required, start, o);
  ASSERT_GT(whole.work, 20'000u);

  std::atomic<bool> cancel{true};
  MaxCoverageOptions cancelled = o;
  cancelled.cancel = &cancel;
  o.max_work = whole.work / 20;  // per selection: less than the first step's
  MaxCoverageOptions timed = o;
  timed.max_work = 0;
  timed.time_limit_s = 1e-9;
  for (const MaxCoverageOptions* stop : {&cancelled, &o, &timed}) {
    const CoverDescent d = DescendByMaxCoverage(in, required, start, *stop);
    EXPECT_GE(CoveredWeight(in, d.cover), required);
    EXPECT_LE(d.cover.size(), start.size());
    EXPECT_LT(d.work, whole.work);
    EXPECT_EQ(d.time_limited, stop == &timed);
  }
}

TEST(CoverMip, MatchesBruteForceAndProvesIt) {
  const int instances = ForEachSmallInstance(
      [](const Visible& v, const CoverInstance& in, uint64_t required, int brute, uint64_t seed) {
        const auto warm = GreedyCover(in, required, {});
        MipOptions o;
        o.seed = seed;
        auto mip = SolveCoverMip(in, required, warm, o);
        ASSERT_TRUE(mip.ok()) << mip.status();
        EXPECT_EQ(static_cast<int>(mip->chosen.size()), brute)
            << "seed " << seed << " required " << required;
        EXPECT_GE(Covered(v, 70, MaskOf(mip->chosen)), required);
        EXPECT_TRUE(mip->optimal);
        EXPECT_EQ(mip->lower_bound, brute);
      });
  EXPECT_EQ(instances, 100);
}

TEST(CoverMip, CostsChangeTheAnswer) {
  // Candidate 0 sees everything; 1 and 2 see half each. With unit costs one stop wins; when 0
  // costs more than 1 and 2 together, the pair does.
  const Visible v = {{0, 1, 2, 3}, {0, 1}, {2, 3}};
  const CoverInstance in = BuildCoverInstance(v, 4);
  MipOptions o;
  auto unit = SolveCoverMip(in, 4, {1, 2}, o);
  ASSERT_TRUE(unit.ok());
  EXPECT_EQ(unit->chosen, (std::vector<uint32_t>{0}));
  o.cost = {5, 2, 2};
  auto costly = SolveCoverMip(in, 4, {0}, o);
  ASSERT_TRUE(costly.ok());
  EXPECT_EQ(costly->chosen, (std::vector<uint32_t>{1, 2}));
  EXPECT_DOUBLE_EQ(costly->objective, 4);
  EXPECT_DOUBLE_EQ(costly->lower_bound, 4);
}

TEST(CoverMip, RefusesAWarmStartThatDoesNotCover) {
  const Visible v = {{0, 1}, {2}};
  const CoverInstance in = BuildCoverInstance(v, 3);
  EXPECT_EQ(SolveCoverMip(in, 3, {0}, {}).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(SolveCoverMip(in, 4, {0, 1}, {}).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(CoverMip, ACancelledSearchKeepsTheWarmStart) {
  const Visible v = RandomInstance(30, 200, 7);
  const CoverInstance in = BuildCoverInstance(v, 200);
  const uint64_t required = RequiredWeight(in, 1.0);
  const auto warm = GreedyCover(in, required, {});
  std::atomic<bool> cancel{true};
  MipOptions o;
  o.cancel = &cancel;
  auto mip = SolveCoverMip(in, required, warm, o);
  ASSERT_TRUE(mip.ok());
  EXPECT_TRUE(mip->cancelled);
  EXPECT_GE(CoveredWeight(in, mip->chosen), required);
  EXPECT_LE(mip->chosen.size(), warm.size());
  EXPECT_LE(mip->lower_bound, mip->objective);
}

// A cancel reaches the LP bound and CBC within a simplex iteration, not at their next round or
// node: one resolve of a building's LP took 5 s (a cancelled duplex plan ended that late).
TEST(CoverMip, ACancelDuringALongSolveEndsItPromptly) {
  const Visible v = RandomInstance(4000, 30000, 5);
  const CoverInstance in = BuildCoverInstance(v, 30000);
  const uint64_t required = RequiredWeight(in, 0.99);
  const auto warm = GreedyCover(in, required, {});
  std::atomic<bool> cancel{false};
  MipOptions o;
  o.cancel = &cancel;
  o.time_limit_s = 60;
  std::atomic<bool> done{false};
  absl::StatusOr<MipCover> mip;
  const auto started = std::chrono::steady_clock::now();
  std::thread solve([&] {
    mip = SolveCoverMip(in, required, warm, o);
    done = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const bool finished_first = done;
  cancel = true;
  const auto cancelled_at = std::chrono::steady_clock::now();
  solve.join();
  const double after_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - cancelled_at).count();
  ASSERT_FALSE(finished_first) << "the instance solved in under 0.5 s: it tests nothing";
  ASSERT_TRUE(mip.ok()) << mip.status();
  EXPECT_TRUE(mip->cancelled);
  EXPECT_GE(CoveredWeight(in, mip->chosen), required);
#ifdef COVPLAN_SANITIZED
  const double kPromptS = 2.5;  // the sanitizers slow every unit of work down
#else
  const double kPromptS = 0.5;
#endif
  EXPECT_LT(after_s, kPromptS) << "reduction " << mip->seconds_reduce << " s, LP "
                               << mip->seconds_bound << " s; ran "
                               << std::chrono::duration<double>(cancelled_at - started).count()
                               << " s before the cancel";
}

// Through SelectViewpoints: never more viewpoints than greedy at the same coverage target, the
// reported rewards add up to what is covered, and the bound is honest.
TEST(SetCoverMip, NoWorseThanGreedyAtTheSameCoverage) {
  for (uint64_t seed = 1; seed <= 10; ++seed) {
    const Visible v = RandomInstance(18, 90, seed);
    SelectionOptions o;
    o.coverage_target = 0.95;
    o.min_reward = 1;
    Context ctx;
    auto greedy = SelectViewpoints(v, 90, o, ctx);
    o.selector = Selector::kMip;
    auto mip = SelectViewpoints(v, 90, o, ctx);
    ASSERT_TRUE(greedy.ok() && mip.ok());
    EXPECT_LE(mip->chosen.size(), greedy->chosen.size());
    uint64_t sum = 0;
    for (uint32_t r : mip->rewards) sum += r;
    EXPECT_EQ(sum, mip->covered);
    EXPECT_GE(mip->covered, static_cast<size_t>(std::ceil(0.95 * (90 - mip->unseen) - 1e-9)));
    EXPECT_TRUE(mip->proven_optimal);
    EXPECT_EQ(mip->lower_bound, mip->chosen.size());
    const CoverInstance in = BuildCoverInstance(v, 90);
    EXPECT_EQ(static_cast<int>(mip->chosen.size()),
              BruteForceMinimum(v, 90, RequiredWeight(in, 0.95)));
  }
}

TEST(SetCoverMip, NeedsACoverageTarget) {
  SelectionOptions o;
  o.selector = Selector::kMip;
  o.coverage_target = 0;
  Context ctx;
  EXPECT_EQ(SelectViewpoints(Visible{{0}}, 1, o, ctx).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace covplan
