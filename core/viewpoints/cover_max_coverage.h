// Maximum coverage with a fixed number of stops on a CoverInstance: the "near miss" of a cover.
// When the smallest cover found has k candidates, the k - 1 candidates that cover the most
// weight show where a cover of k - 1 would have to stand; candidate refinement puts rings
// around them (candidate_refinement.h), so the next instance can offer such a cover.
//
//   1. From `start`, the selected candidate with the least own weight (groups no other
//      selected one covers; the lower index on ties) is dropped until `stops` are left.
//   2. Steepest swaps: each selected candidate in turn is replaced by the candidate that adds
//      the most weight in its place (the lower index on ties), when that covers more than
//      before; passes repeat until one changes nothing.
//   3. `restarts` times: from the best selection so far, `perturbation` selected candidates drawn
//      at random are replaced by candidates drawn at random among those that see a group the
//      selection leaves uncovered, then step 2 again. The best selection is kept.
// The groups the selection leaves uncovered are kept in a list as it changes, and a move's gains
// are counted on their candidate lists only, so a swap costs about the uncovered groups' list
// entries (few near the coverage target) and no move scans every group.
//
// DescendByMaxCoverage applies it to a cover of `required` weight: while the k - 1 candidates
// found from the k of the cover still cover `required`, they are the cover. It ends with the
// smallest cover reached and its near miss (the last k - 1, short of `required`). The
// iterated search (cover_iterated_search.h) removes stops and repairs the cover greedily; this
// moves every stop at once towards coverage (docs/benchmarks.md has what each finds).
//
// Reproducible: the draws come from `seed` alone (std::mt19937_64; a descent's step k uses
// seed + k); `max_work` (list entries visited, all scans counted, per selection) is the
// deterministic budget, checked between swaps. `time_limit_s` (per call; for a descent, all of
// its steps) and `cancel` are safety nets: when the time limit stops a search first, the answer
// depends on the machine and `time_limited` says so; a cancelled search returns what it has.
//
// Thread safety: a pure function of its arguments; calls may run concurrently.
#ifndef COVPLAN_CORE_VIEWPOINTS_COVER_MAX_COVERAGE_H_
#define COVPLAN_CORE_VIEWPOINTS_COVER_MAX_COVERAGE_H_

#include <atomic>
#include <cstdint>
#include <vector>

#include "core/viewpoints/cover_instance.h"

namespace covplan {

struct MaxCoverageOptions {
  uint64_t seed = 0;
  int restarts = 30;
  int perturbation = 3;
  uint64_t max_work = 200'000'000;            // list entries; 0: no limit
  double time_limit_s = 0;                    // <= 0: none
  const std::atomic<bool>* cancel = nullptr;  // read between swaps; not owned
};

struct MaxCoverageResult {
  std::vector<uint32_t> chosen;  // ascending, min(stops, distinct candidates of start) of them
  uint64_t covered = 0;          // weight `chosen` covers
  uint64_t work = 0;
  bool time_limited = false;
};

// `start`: candidate indices (duplicates ignored). With fewer than `stops` distinct candidates
// in it, no candidate is added: the answer is `start` improved by swaps.
MaxCoverageResult MaxCoverageSelection(const CoverInstance& instance,
                                       const std::vector<uint32_t>& start, size_t stops,
                                       const MaxCoverageOptions& options);

struct CoverDescent {
  std::vector<uint32_t> cover;      // ascending; covers `required`, no larger than the start
  std::vector<uint32_t> near_miss;  // ascending; cover.size() - 1 candidates (empty for none)
  uint64_t near_miss_covered = 0;   // < required unless near_miss is empty
  int steps = 0;                    // covers found one smaller than the one before
  uint64_t work = 0;
  bool time_limited = false;
};

// `cover` must cover `required` (otherwise it is returned as it is, sorted, with no near miss).
CoverDescent DescendByMaxCoverage(const CoverInstance& instance, uint64_t required,
                                  std::vector<uint32_t> cover, const MaxCoverageOptions& options);

}  // namespace covplan

#endif  // COVPLAN_CORE_VIEWPOINTS_COVER_MAX_COVERAGE_H_
