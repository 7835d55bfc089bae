// Waypoint order (paper §III-E) as a travelling-salesman path over a cost matrix.
//
// Node 0 is the robot's start and stays first; the path is open (ends at its last waypoint)
// unless return_to_start closes it back to node 0. The original closed its tour at the best
// viewpoint and visited that viewpoint twice; here every waypoint appears exactly once.
//
//   exact   Held–Karp dynamic programming, O(2^n n^2): at most kMaxExactTspWaypoints waypoints
//           after the start (tests, tiny plans).
//   mst_sa  the paper's: preorder walk of a minimum spanning tree (Prim, from the start), then
//           simulated annealing with T0 = 5, T <- 0.99 T per step, four mutators (move a node,
//           swap two, reverse a segment, reverse two segments), the best of the four taken per
//           step (the original's use_best_mutator), Metropolis acceptance, best path kept.
//   ils     (default) iterated local search: nearest-neighbour start, 2-opt and Or-opt over
//           K-nearest neighbour lists to a local optimum, then double-bridge kicks, keeping
//           the best; independent restarts in parallel (oneTBB), restart r seeded with
//           seed + r, so the result does not depend on the thread count.
//
// Costs must be symmetric; kInfinity marks unreachable pairs (a path using one is reported by
// the caller, never silently accepted).
#ifndef COVPLAN_CORE_ROUTE_TSP_H_
#define COVPLAN_CORE_ROUTE_TSP_H_

#include <atomic>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace covplan {

// The most waypoints (besides the start) the exact solver takes: 2^12 x 13^2 states.
inline constexpr int kMaxExactTspWaypoints = 12;

inline constexpr double kInfinity = std::numeric_limits<double>::infinity();

class CostMatrix {
 public:
  explicit CostMatrix(size_t n) : n_(n), c_(n * n, 0.0) {}
  size_t size() const { return n_; }
  double operator()(size_t i, size_t j) const { return c_[i * n_ + j]; }
  double& at(size_t i, size_t j) { return c_[i * n_ + j]; }

 private:
  size_t n_;
  std::vector<double> c_;
};

enum class TspSolver { kIls, kMstSa, kExact };
absl::StatusOr<TspSolver> ParseTspSolver(const std::string& name);
const char* TspSolverName(TspSolver s);

struct TspOptions {
  TspSolver solver = TspSolver::kIls;
  bool return_to_start = false;
  uint64_t seed = 0;
  // ils
  int restarts = 8;
  int kicks_per_restart = 300;
  int neighbours = 10;
  // mst_sa (the original's constants)
  int sa_steps = 100000;
  double sa_initial_temperature = 5.0;
  double sa_cooling = 0.99;
  // Set (by another thread) to stop: the iterative solvers look at it every kick or step and
  // SolveTsp returns Cancelled. Null: never. Not owned.
  const std::atomic<bool>* cancel = nullptr;
};

struct TspResult {
  std::vector<uint32_t> order;  // node indices, order[0] = 0
  double cost = 0;              // path cost (plus the way back for return_to_start)
  double start_cost = 0;        // cost of the construction the solver started from
};

// Cost of visiting `order` (from order[0]); closes the loop when return_to_start.
double PathCost(const CostMatrix& c, const std::vector<uint32_t>& order, bool return_to_start);

absl::StatusOr<TspResult> SolveTsp(const CostMatrix& costs, const TspOptions& options);

}  // namespace covplan

#endif  // COVPLAN_CORE_ROUTE_TSP_H_
