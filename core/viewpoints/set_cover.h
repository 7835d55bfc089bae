// Viewpoint selection as set cover with a minimum reward (paper §III-D, §IV-A).
//
//   greedy              take the candidate that covers the most uncovered targets while that
//                       gain is >= min_reward; lazy evaluation (a max-heap of stale gains:
//                       gains only fall, so a popped entry whose recomputed gain still tops the
//                       heap is the true maximum) gives the eager result with far fewer updates.
//                       Ties go to the lower candidate index.
//   greedy_no_redundancy  greedy, then after each pick every selected viewpoint that covers
//                       at most max_lost targets nobody else selected covers is dropped for
//                       good (backtracking); needs max_lost < min_reward, or a fresh pick could
//                       be dropped at once.
//   probabilistic       repetitions of: pick rank round(X), X ~ Exp(λ), among the candidates
//                       with gain >= min_reward sorted by gain (the original's exponential
//                       rank distribution); keep the run with the fewest viewpoints, then the
//                       fewest uncovered targets. Repetition r uses seed + r, so the result
//                       does not depend on the thread count.
//   mip                 the fewest viewpoints that cover coverage_target of the observable
//                       target: targets grouped by the candidates that see them
//                       (cover_instance.h), a greedy cover improved by local search
//                       (cover_local_search.h), by the seeded iterated search
//                       (cover_iterated_search.h) and by the max-coverage descent
//                       (cover_max_coverage.h), then the LP bound and COIN-OR CBC's branch
//                       and cut warm-started by it (cover_mip.h), and when that proves nothing,
//                       the two searches again while time is left. Instances over
//                       kMaxMipNonzeros keep the searches' cover and a counting bound.
//                       min_reward does not apply.
#ifndef COVPLAN_CORE_VIEWPOINTS_SET_COVER_H_
#define COVPLAN_CORE_VIEWPOINTS_SET_COVER_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/util/context.h"
#include "core/viewpoints/visibility_sets.h"

namespace covplan {

enum class Selector { kGreedy, kGreedyNoRedundancy, kProbabilistic, kMip };
absl::StatusOr<Selector> ParseSelector(const std::string& name);
const char* SelectorName(Selector s);

struct SelectionOptions {
  Selector selector = Selector::kGreedy;
  uint32_t min_reward = 100;   // paper §IV-A
  uint32_t max_lost = 99;      // original config
  double lambda = 0.8;         // original (hard-coded there)
  uint32_t repetitions = 100;  // original config
  uint64_t seed = 0;
  // After the selector stops (min_reward), viewpoints are added greedily, whatever their gain,
  // until this share of the observable target (what some candidate sees) is covered; 0: off,
  // the paper's selection (a request's default is 0.99: plan_options.h).
  double coverage_target = 0.0;
  // mip: CBC's budget. The node limit is deterministic; the time limit is a safety net (when it
  // stops the search, the plan may depend on the machine's speed, and a warning says so).
  double mip_time_limit_s = 30;
  int mip_max_nodes = 20000;
  // mip: the iterated local search (cover_iterated_search.h) before CBC, and again after it
  // when the program proved nothing. Its budget per run, in list entries visited (about 10^9 a
  // second), is deterministic; the first run also stops at a third of mip_time_limit_s, the
  // second at what is left of it.
  uint64_t search_work = 6'000'000'000;
};

// The largest candidate-group incidence count the mip selector gives CBC.
inline constexpr size_t kMaxMipNonzeros = 60'000'000;

struct Selection {
  std::vector<uint32_t> chosen;   // candidate indices in selection order
  std::vector<uint32_t> rewards;  // gain of each when it was picked (the cut-off curve)
  size_t covered = 0;
  size_t unseen = 0;               // targets no candidate sees
  size_t below_min_reward = 0;     // seen by some candidate, left uncovered
  std::vector<char> covered_mask;  // per target
  // mip's certificate: no selection among these candidates with fewer than lower_bound
  // viewpoints covers coverage_target of the observable target (0: no bound computed).
  uint32_t lower_bound = 0;
  bool proven_optimal = false;
  std::string solver_note;  // why the bound may be loose (limits, instance size); "" if none
  size_t cover_groups = 0;  // distinct visibility patterns (the program's rows)
};

// visible[c] = sorted target ids candidate c sees.
absl::StatusOr<Selection> SelectViewpoints(const VisibilitySets& visible, size_t target_count,
                                           const SelectionOptions& options, Context& ctx);

// A Selection of the given candidates, re-listed in greedy order (each next the one adding the
// most targets, the lower index on ties) with their gains, masks and counts filled in.
Selection SelectionOf(const VisibilitySets& visible, size_t target_count,
                      std::vector<uint32_t> chosen);

}  // namespace covplan

#endif  // COVPLAN_CORE_VIEWPOINTS_SET_COVER_H_
