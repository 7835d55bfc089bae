#include "core/route/tsp.h"

#include <gtest/gtest.h>

#include <random>

namespace covplan {
namespace {

// Random points in a 30 x 20 m plane: Euclidean costs are metric.
CostMatrix RandomMetric(std::mt19937& rng, size_t n) {
  std::uniform_real_distribution<double> x(0, 30), y(0, 20);
  std::vector<std::pair<double, double>> p(n);
  for (auto& q : p) q = {x(rng), y(rng)};
  CostMatrix c(n);
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < n; ++j)
      c.at(i, j) = std::hypot(p[i].first - p[j].first, p[i].second - p[j].second);
  }
  return c;
}

TspResult Solve(const CostMatrix& c, TspSolver solver, bool closed = false, uint64_t seed = 1) {
  TspOptions o;
  o.solver = solver;
  o.return_to_start = closed;
  o.seed = seed;
  auto r = SolveTsp(c, o);
  EXPECT_TRUE(r.ok()) << r.status();
  return r.ok() ? *r : TspResult();
}

void ExpectPermutationFromStart(const TspResult& r, size_t n) {
  ASSERT_EQ(r.order.size(), n);
  EXPECT_EQ(r.order[0], 0u) << "the path starts at the robot's start";
  std::vector<uint32_t> sorted = r.order;
  std::sort(sorted.begin(), sorted.end());
  for (uint32_t i = 0; i < n; ++i) EXPECT_EQ(sorted[i], i) << "every waypoint exactly once";
}

TEST(Tsp, IlsWithinHalfAPercentOfExact) {
  std::mt19937 rng(42);
  double worst_gap = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const size_t n = 9 + trial % 5;  // 8-12 waypoints plus the start
    const CostMatrix c = RandomMetric(rng, n);
    for (bool closed : {false, true}) {
      const TspResult exact = Solve(c, TspSolver::kExact, closed);
      const TspResult ils = Solve(c, TspSolver::kIls, closed, trial);
      ExpectPermutationFromStart(exact, n);
      ExpectPermutationFromStart(ils, n);
      EXPECT_NEAR(PathCost(c, exact.order, closed), exact.cost, 1e-9);
      EXPECT_GE(ils.cost, exact.cost - 1e-9);
      EXPECT_LE(ils.cost, exact.cost * 1.005) << "trial " << trial << " closed " << closed;
      EXPECT_LE(ils.cost, ils.start_cost + 1e-9) << "never worse than its start";
      worst_gap = std::max(worst_gap, ils.cost / exact.cost - 1);
    }
  }
  RecordProperty("worst_gap_percent", std::to_string(100 * worst_gap));
}

TEST(Tsp, MstSaIsAValidPathNeverWorseThanItsStart) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 10; ++trial) {
    const CostMatrix c = RandomMetric(rng, 12);
    const TspResult sa = Solve(c, TspSolver::kMstSa);
    ExpectPermutationFromStart(sa, 12);
    EXPECT_LE(sa.cost, sa.start_cost + 1e-9);
    EXPECT_GE(sa.cost, Solve(c, TspSolver::kExact).cost - 1e-9);
  }
}

TEST(Tsp, OpenPathKeepsTheStartAndDoesNotReturn) {
  // Points on a line; the start in the middle at x = 0: the best open path goes to one end,
  // then to the other (cost 1 + 3 = 4 from x = 0 to -1 to 2), never back to the start.
  const std::vector<double> x = {0, -1, 1, 2};
  CostMatrix c(4);
  for (size_t i = 0; i < 4; ++i) {
    for (size_t j = 0; j < 4; ++j) c.at(i, j) = std::abs(x[i] - x[j]);
  }
  for (TspSolver s : {TspSolver::kExact, TspSolver::kIls, TspSolver::kMstSa}) {
    const TspResult r = Solve(c, s);
    EXPECT_EQ(r.order[0], 0u) << TspSolverName(s);
    EXPECT_NEAR(r.cost, 4.0, 1e-9) << TspSolverName(s);
  }
  EXPECT_NEAR(Solve(c, TspSolver::kExact, /*closed=*/true).cost, 6.0, 1e-9);
}

TEST(Tsp, InfinitePairsAreAvoidedWhenPossible) {
  std::mt19937 rng(3);
  CostMatrix c = RandomMetric(rng, 10);
  // Waypoints 3 and 4 cannot reach each other directly (e.g. a locked door between them).
  c.at(3, 4) = c.at(4, 3) = kInfinity;
  for (TspSolver s : {TspSolver::kExact, TspSolver::kIls, TspSolver::kMstSa}) {
    const TspResult r = Solve(c, s);
    EXPECT_TRUE(std::isfinite(r.cost)) << TspSolverName(s);
    ExpectPermutationFromStart(r, 10);
  }
  // Waypoint 5 reachable from nowhere: any path is infinite, and says so.
  for (size_t i = 0; i < 10; ++i) c.at(i, 5) = c.at(5, i) = i == 5 ? 0 : kInfinity;
  EXPECT_TRUE(std::isinf(Solve(c, TspSolver::kIls).cost));
}

TEST(Tsp, SeededAndReproducible) {
  std::mt19937 rng(11);
  const CostMatrix c = RandomMetric(rng, 60);
  const TspResult a = Solve(c, TspSolver::kIls, false, 5), b = Solve(c, TspSolver::kIls, false, 5);
  EXPECT_EQ(a.order, b.order);
  EXPECT_LT(a.cost, a.start_cost);
  const TspResult s1 = Solve(c, TspSolver::kMstSa, false, 5),
                  s2 = Solve(c, TspSolver::kMstSa, false, 5);
  EXPECT_EQ(s1.order, s2.order);
  EXPECT_LE(a.cost, s1.cost * 1.02) << "ils is at least about as good as the paper's MST+SA";
}

TEST(Tsp, BadInputIsRejected) {
  CostMatrix c(3);
  c.at(0, 1) = -1;
  TspOptions o;
  EXPECT_EQ(SolveTsp(c, o).status().code(), absl::StatusCode::kInvalidArgument);
  o.solver = TspSolver::kExact;
  EXPECT_EQ(SolveTsp(CostMatrix(20), o).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_FALSE(ParseTspSolver("concorde").ok());
}

}  // namespace
}  // namespace covplan
