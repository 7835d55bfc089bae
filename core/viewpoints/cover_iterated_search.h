// Iterated local search for minimum partial set cover on a CoverInstance ("ruin and
// recreate"): from a cover of `required` weight, each iteration
//   1. ruins: removes a random selected candidate and up to two selected candidates that share
//      the most weight with it (of five drawn at random among the closest);
//   2. recreates: adds, greedily by the weight of the lost groups each covers (ties at random),
//      candidates other than the removed ones until `required` is covered again (the removed
//      ones only when the others cannot);
//   3. drops redundant candidates (least own weight first) while `required` stays covered;
// and keeps the result when it has no more candidates than before (so it walks plateaus), else
// restores the selection. The answer is the smallest selection seen, the first on ties; it
// covers `required` whenever the start does, and never has more candidates than the start.
//
// Reproducible: the random choices come from `seed` alone (std::mt19937_64, whose sequence the
// standard fixes); `max_iterations`, `max_work` and `max_idle_iterations` are the deterministic
// budgets. `time_limit_s` and `cancel`
// are safety nets: when either stops the search first, the answer depends on the machine
// (IteratedSearchResult::time_limited says so).
//
// Thread safety: a pure function of its arguments; calls may run concurrently.
#ifndef COVPLAN_CORE_VIEWPOINTS_COVER_ITERATED_SEARCH_H_
#define COVPLAN_CORE_VIEWPOINTS_COVER_ITERATED_SEARCH_H_

#include <atomic>
#include <cstdint>
#include <vector>

#include "core/viewpoints/cover_instance.h"

namespace covplan {

struct IteratedSearchOptions {
  uint64_t seed = 0;
  int max_iterations = 1'000'000;
  // List entries (a candidate's groups, a group's candidates) visited, summed over the
  // iterations; the search stops before the first iteration past it (0: no limit). About 10^9 a
  // second on one core of this project's machines.
  uint64_t max_work = 0;
  // Iterations in a row without a smaller selection after which the search ends (0: no limit).
  int max_idle_iterations = 2000;
  double time_limit_s = 0;                    // <= 0: none
  const std::atomic<bool>* cancel = nullptr;  // read every iteration; not owned
};

struct IteratedSearchResult {
  std::vector<uint32_t> chosen;  // ascending
  int iterations = 0;
  int improvements = 0;  // iterations that found a smaller selection than any before
  uint64_t work = 0;     // list entries visited
  bool time_limited = false;
  bool cancelled = false;
};

// `start` must cover `required` (otherwise it is returned as it is, sorted).
IteratedSearchResult IteratedCoverSearch(const CoverInstance& instance, uint64_t required,
                                         std::vector<uint32_t> start,
                                         const IteratedSearchOptions& options);

}  // namespace covplan

#endif  // COVPLAN_CORE_VIEWPOINTS_COVER_ITERATED_SEARCH_H_
