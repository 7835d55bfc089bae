// Candidates added where small covers put their stops (adaptive candidates). The base grid
// samples the reachable floor at spacing_m at random (candidate_generator.h), so the smallest
// cover of its visible sets is limited by where its points happened to fall. Each round:
//
//   1. `covers` quick covers of the current candidates at the coverage target: greedy and the
//      local search (cover_local_search.h), then the iterated search from that start with
//      seeds seed + round, seed + 1000 + round, ... at a small work budget
//      (cover_iterated_search.h); their stops, pooled; then (`near_miss`) the smallest one's
//      max-coverage descent (cover_max_coverage.h, seed + round): the stops of the cover it
//      ends with and of its near miss, the k - 1 stops that cover the most where k cover
//      enough. The near miss's rings are where a cover one stop smaller can appear
//      (docs/benchmarks.md measures what they and the fifth round bring);
//   2. new positions on a ring around each pooled stop: `directions` points at
//      spacing_m · ring_share^round, snapped onto the navmesh region reachable from the start
//      (a point the snap moves by more than half the ring's radius, or one closer than half of
//      it to an existing position on the same floor, is dropped);
//   3. their visible sets, by the base grid's check chain (visibility.h), kept to the targets the
//      base grid sees, and appended to the candidates.
//
// Step 3's restriction keeps the coverage target's meaning: the observable target stays what the
// base grid sees, so 99 % is 99 % of the same targets with or without refinement, and the
// added candidates can only offer better places to see them from. (A few metres off, a stop
// may see surface no grid point does, through a gap or over a counter; counting it would let a
// selection trade the targets around it for such views and cover less of the rooms it drives
// through.) What refined stops see beyond the base grid's targets is therefore not counted as
// covered: the plan's coverage is a lower bound of what its stops see.
//
// The rounds stop early when a round adds no position, when MaxRefinedCandidates were added,
// or when the candidate-pattern pairs reach `max_nonzeros` (the integer program's input). A
// round that would take them past kMaxMipNonzeros (where the program gets no bound,
// set_cover.h) is undone.
//
// Time: the searches stop at their work budgets (about a second each at 10^9 list entries; the
// descent at near_miss_work per step) or at search_time_limit_s; the added candidates' visible
// sets cost what the base grid's cost per candidate. None of it counts against
// SelectionOptions::mip_time_limit_s, which the selector then has whole.
//
// Deterministic: rings are laid out in stop order and the searches stop at work budgets with
// seeds from the request (their time limits are safety nets). Thread safety: none of its own;
// ComputeRewards runs in parallel inside.
#ifndef COVPLAN_CORE_VIEWPOINTS_CANDIDATE_REFINEMENT_H_
#define COVPLAN_CORE_VIEWPOINTS_CANDIDATE_REFINEMENT_H_

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/model/model_bundle.h"
#include "core/util/context.h"

namespace covplan {

struct ViewpointRequest;  // viewpoint_stage.h
struct ViewpointResult;

struct RefinementOptions {
  int rounds = 5;  // 0: off
  int covers = 3;  // quick covers per round whose stops get rings
  int directions = 8;
  double ring_share =
      0.6;  // in (0, 1]: ring radius = spacing_m · ring_share^round, round 1, 2, ...
  uint64_t search_work = 1'000'000'000;   // per quick cover's iterated search, in list entries
  bool near_miss = true;                  // rings around the descent's cover and near miss too
  uint64_t near_miss_work = 200'000'000;  // per max-coverage selection of the descent
  double search_time_limit_s = 5;         // per quick cover's search and descent, a safety net
  size_t max_added = 50000;               // candidates added over all rounds, at most
  double max_added_per_base = 4;          // and at most this many per base grid candidate
  size_t max_nonzeros = 40'000'000;       // no further round once the instance has this many
};

// The most candidates RefineCandidates adds to a grid of `base_candidates` (0 when off): what a
// request's cost estimate counts for them (plan_options.h).
size_t MaxRefinedCandidates(const RefinementOptions& options, size_t base_candidates);

struct RefinementReport {
  size_t base_candidates = 0;
  size_t base_observable = 0;  // targets the base grid sees (and so the refined set)
  std::vector<size_t> cover;   // per round that ran, the first quick cover's size
  std::vector<size_t> added;   // per round that ran, candidates added (kept)
  bool time_limited = false;   // a search stopped at its time limit: machine-dependent
  bool size_limited = false;   // a round was undone, or none started, at the size guards
  size_t total_added() const;
};

// Appends the rounds' candidates and their visible sets to `r` (candidates.candidates,
// candidates.position_count, rewards.visible; their check counts added to rewards.stats).
// `r.reachable` must hold the polygons reachable from the start, as ComputeRewardsOnly leaves
// it. Needs request.selection.coverage_target > 0 (otherwise, and with rounds = 0, `r` is left
// as it is). InvalidArgument for options out of range.
absl::StatusOr<RefinementReport> RefineCandidates(const ModelBundle& bundle,
                                                  const ViewpointRequest& request,
                                                  const RefinementOptions& options,
                                                  ViewpointResult& r, Context& ctx);

}  // namespace covplan

#endif  // COVPLAN_CORE_VIEWPOINTS_CANDIDATE_REFINEMENT_H_
