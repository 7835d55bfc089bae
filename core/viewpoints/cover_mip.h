// Minimum partial set cover as an integer program, solved by COIN-OR CBC (branch and cut over
// Clp's LP relaxation):
//
//   min  sum_c cost_c x_c
//   s.t. sum_{c sees g} x_c - y_g >= 0     for every group g
//        sum_g weight_g y_g >= required
//        x_c in {0, 1},  0 <= y_g <= 1
//
// y_g needs no integrality: for integer x it can be 1 exactly when g is covered. When required
// is the whole observable weight, y is left out and every row is sum x_c >= 1. Before CBC sees
// the instance, candidates that see nothing, and candidates whose groups are a subset of a
// lower-or-equal-cost candidate's (duplicates included), are taken out: some optimal cover
// avoids them.
//
// Row generation: most groups are seen by many candidates and covered by any good selection.
//   1. The bound. The LP relaxation by cutting planes: groups start out counted as covered,
//      each round adds the groups whose row the LP's x violates most, and the dual simplex
//      resumes, until no row is violated (the whole LP's optimum) or half the time is used.
//      Every LP on a subset of the rows is a relaxation, so every value is a lower bound.
//   2. The cover (only when step 1 converged: CBC's root solves that LP again and reads no
//      clock meanwhile, so an LP that took more than its time would run CBC past the deadline).
//      CBC on the groups the LP ended with (the others counted as covered), warm
//      started; while its answer leaves more than allowed uncovered on all groups, the
//      heaviest groups it misses are added and CBC runs again. An answer that is optimal for
//      such a relaxation and covers `required` on all groups is optimal; CBC's bound on a
//      relaxation is a bound of the whole.
//
// The warm start (a feasible cover, e.g. from the local search) is CBC's first incumbent in
// every round, so the answer is never worse than it. With integer costs the optimum is at least
// ceil(bound).
//
// Reproducible: CBC runs single-threaded with the given seed; the node limit (per CBC round) is
// the deterministic budget. The time limit is a safety net: when it stops the LP's cutting
// planes or a CBC round first, the answer may depend on the machine's speed
// (MipCover::time_limited says so).
//
// Thread safety: each call builds its own solver; calls may run concurrently.
#ifndef COVPLAN_CORE_VIEWPOINTS_COVER_MIP_H_
#define COVPLAN_CORE_VIEWPOINTS_COVER_MIP_H_

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/viewpoints/cover_instance.h"

namespace covplan {

struct MipOptions {
  double time_limit_s = 30;
  int max_nodes = 20000;
  uint64_t seed = 0;
  // Per-candidate cost (empty: 1 each, the stop count). Integer-valued costs keep the bound's
  // rounding valid; others are allowed, and the bound is then reported as is.
  std::vector<double> cost;
  const std::atomic<bool>* cancel = nullptr;  // read at every node; not owned
};

struct MipCover {
  std::vector<uint32_t> chosen;  // candidate indices, ascending
  double objective = 0;          // cost of `chosen`
  double lower_bound = 0;        // no cover at `required` costs less
  bool optimal = false;          // proven: objective - lower_bound < 1 for integer costs
  bool time_limited = false;
  bool node_limited = false;
  bool cancelled = false;
  bool cbc_skipped = false;  // the LP did not converge in its time: no CBC, the warm start stands
  size_t columns = 0;        // candidates left after the reductions
  size_t rows = 0;           // groups the last program had (row generation adds them as needed)
  int rounds = 0;            // programs solved
  int nodes = 0;             // branch-and-bound nodes searched, all rounds
  double root_bound = 0;     // the whole program's LP relaxation (as far as it got)
  double seconds_reduce = 0, seconds_mip = 0, seconds_bound = 0;
};

// `warm_start` must cover `required` (InvalidArgument otherwise). required <= observable weight.
absl::StatusOr<MipCover> SolveCoverMip(const CoverInstance& instance, uint64_t required,
                                       const std::vector<uint32_t>& warm_start,
                                       const MipOptions& options);

}  // namespace covplan

#endif  // COVPLAN_CORE_VIEWPOINTS_COVER_MIP_H_
