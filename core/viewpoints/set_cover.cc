#include "core/viewpoints/set_cover.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <queue>
#include <random>

#include "absl/strings/str_format.h"
#include "core/util/parallel_for.h"
#include "core/util/stages.h"
#include "core/viewpoints/cover_instance.h"
#include "core/viewpoints/cover_iterated_search.h"
#include "core/viewpoints/cover_local_search.h"
#include "core/viewpoints/cover_max_coverage.h"
#include "core/viewpoints/cover_mip.h"

namespace covplan {
namespace {

using Visible = VisibilitySets;

// Candidates that see each target (CSR).
struct Inverted {
  std::vector<uint32_t> start, ids;
  Inverted(const Visible& visible, size_t targets) : start(targets + 1, 0) {
    for (const auto& v : visible) {
      for (uint32_t t : v) ++start[t + 1];
    }
    for (size_t t = 1; t <= targets; ++t) start[t] += start[t - 1];
    ids.resize(start[targets]);
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (uint32_t c = 0; c < visible.size(); ++c) {
      for (uint32_t t : visible[c]) ids[fill[t]++] = c;
    }
  }
  size_t count(uint32_t t) const { return start[t + 1] - start[t]; }
};

// `seen`: VisibilitySets::Seen of the instance.
void Finish(const std::vector<char>& seen, size_t targets, Selection& s) {
  s.covered = 0;
  s.unseen = s.below_min_reward = 0;
  for (size_t t = 0; t < targets; ++t) {
    if (s.covered_mask[t]) {
      ++s.covered;
    } else if (seen[t]) {
      ++s.below_min_reward;
    } else {
      ++s.unseen;
    }
  }
}

// Lazy greedy on from `s` until `fraction` of the observable targets is covered (or no
// candidate adds any): the coverage target, the same for every selector.
void TopUp(const Visible& visible, const std::vector<char>& observable, double fraction,
           Selection& s) {
  const size_t targets = observable.size();
  const size_t n_observable = std::count(observable.begin(), observable.end(), 1);
  size_t covered = 0;
  for (size_t t = 0; t < targets; ++t) covered += s.covered_mask[t];
  const auto wanted = static_cast<size_t>(std::ceil(fraction * n_observable - 1e-9));
  if (fraction <= 0 || covered >= wanted) return;
  std::vector<char> chosen(visible.size(), 0);
  for (uint32_t c : s.chosen) chosen[c] = 1;
  auto gain = [&](uint32_t c) {
    uint32_t g = 0;
    for (uint32_t t : visible[c]) g += !s.covered_mask[t];
    return g;
  };
  using Entry = std::pair<uint32_t, int64_t>;  // (gain, -index): the lowest index on ties
  std::priority_queue<Entry> heap;
  for (uint32_t c = 0; c < visible.size(); ++c) {
    if (!chosen[c]) heap.push({gain(c), -int64_t{c}});
  }
  while (covered < wanted && !heap.empty()) {
    const auto [stale, neg] = heap.top();
    heap.pop();
    const auto c = static_cast<uint32_t>(-neg);
    const uint32_t g = gain(c);
    if (g == 0) continue;  // adds nothing now; others still may
    if (g != stale) {
      heap.push({g, neg});
      continue;
    }
    s.chosen.push_back(c);
    s.rewards.push_back(g);
    for (uint32_t t : visible[c]) s.covered_mask[t] = 1;
    covered += g;
  }
}

uint32_t Gain(VisibilitySet v, const std::vector<uint32_t>& cover_count) {
  uint32_t g = 0;
  for (uint32_t t : v) g += cover_count[t] == 0;
  return g;
}

// Lazy greedy, optionally dropping redundant viewpoints after each pick.
Selection Greedy(const Visible& visible, size_t targets, const SelectionOptions& o,
                 bool drop_redundant, Context& ctx) {
  const uint32_t n = static_cast<uint32_t>(visible.size());
  std::vector<uint32_t> cover_count(targets, 0);
  std::vector<char> banned(n, 0), selected(n, 0);
  // Heap entries (gain, -index): the largest gain, then the lowest index, on top.
  using Entry = std::pair<uint32_t, int64_t>;
  std::priority_queue<Entry> heap;
  for (uint32_t c = 0; c < n; ++c)
    heap.push({static_cast<uint32_t>(visible[c].size()), -int64_t{c}});
  const Inverted inverted = drop_redundant ? Inverted(visible, targets) : Inverted(Visible(), 0);
  Selection s;
  std::vector<uint32_t> picked_gain(n, 0);
  while (!heap.empty() && !ctx.cancelled()) {
    const auto [stale, neg] = heap.top();
    heap.pop();
    const auto c = static_cast<uint32_t>(-neg);
    if (banned[c] || selected[c]) continue;
    const uint32_t gain = Gain(visible[c], cover_count);
    if (gain != stale) {
      if (gain >= o.min_reward) heap.push({gain, neg});
      continue;
    }
    if (gain < o.min_reward || gain == 0) break;  // the true maximum is below the stop
    selected[c] = 1;
    picked_gain[c] = gain;
    s.chosen.push_back(c);
    for (uint32_t t : visible[c]) ++cover_count[t];
    if (drop_redundant) {
      // Backtracking: drop earlier picks now (nearly) covered by the others.
      for (size_t k = 0; k + 1 < s.chosen.size(); ++k) {
        const uint32_t v = s.chosen[k];
        if (!selected[v]) continue;
        uint32_t unique = 0;
        for (uint32_t t : visible[v]) unique += cover_count[t] == 1;
        if (unique > o.max_lost) continue;
        selected[v] = 0;
        banned[v] = 1;
        for (uint32_t t : visible[v]) {
          if (--cover_count[t] == 0) {
            // Uncovered again: candidates that see t gain; give them fresh heap entries.
            for (uint32_t j = inverted.start[t]; j < inverted.start[t + 1]; ++j) {
              const uint32_t other = inverted.ids[j];
              if (!banned[other] && !selected[other]) {
                heap.push({Gain(visible[other], cover_count), -int64_t{other}});
              }
            }
          }
        }
      }
    }
    if (s.chosen.size() % 16 == 0) ctx.Progress(stages::kSelection, 0.5);
  }
  std::vector<uint32_t> kept;
  for (uint32_t c : s.chosen) {
    if (selected[c]) {
      kept.push_back(c);
      s.rewards.push_back(picked_gain[c]);
    }
  }
  s.chosen = std::move(kept);
  s.covered_mask.assign(targets, 0);
  for (size_t t = 0; t < targets; ++t) s.covered_mask[t] = cover_count[t] > 0;
  return s;
}

// One probabilistic run with incremental gains.
Selection ProbabilisticRun(const Visible& visible, const Inverted& inverted, size_t targets,
                           const SelectionOptions& o, uint64_t seed, const Context& ctx) {
  const uint32_t n = static_cast<uint32_t>(visible.size());
  std::mt19937_64 rng(seed);
  auto uniform = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  std::vector<uint32_t> gain(n);
  for (uint32_t c = 0; c < n; ++c) gain[c] = static_cast<uint32_t>(visible[c].size());
  std::vector<char> covered(targets, 0), selected(n, 0);
  Selection s;
  std::vector<uint32_t> eligible;
  while (!ctx.cancelled()) {
    eligible.clear();
    for (uint32_t c = 0; c < n; ++c) {
      if (!selected[c] && gain[c] >= o.min_reward && gain[c] > 0) eligible.push_back(c);
    }
    if (eligible.empty()) break;
    std::sort(eligible.begin(), eligible.end(), [&](uint32_t a, uint32_t b) {
      return gain[a] != gain[b] ? gain[a] > gain[b] : a < b;
    });
    size_t rank;
    do {
      rank = static_cast<size_t>(std::llround(-std::log(1.0 - uniform()) / o.lambda));
    } while (rank >= eligible.size());
    const uint32_t c = eligible[rank];
    selected[c] = 1;
    s.chosen.push_back(c);
    s.rewards.push_back(gain[c]);
    for (uint32_t t : visible[c]) {
      if (covered[t]) continue;
      covered[t] = 1;
      for (uint32_t j = inverted.start[t]; j < inverted.start[t + 1]; ++j) --gain[inverted.ids[j]];
    }
  }
  s.covered_mask = std::move(covered);
  return s;
}

// The mip selector: the fewest viewpoints at the coverage target, with a lower bound.
absl::StatusOr<Selection> MipSelect(const Visible& visible, size_t targets,
                                    const SelectionOptions& o, Context& ctx) {
  if (!(o.coverage_target > 0) || o.coverage_target > 1) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "selector mip needs a coverage target in (0, 1] (got %g): it finds the fewest "
        "viewpoints that cover that share of what the robot can see",
        o.coverage_target));
  }
  const CoverInstance instance = BuildCoverInstance(visible, targets);
  const uint64_t required = RequiredWeight(instance, o.coverage_target);
  ctx.Progress(stages::kSelection, 0.2);
  std::vector<uint32_t> cover = GreedyCover(instance, required, {});
  cover = ImproveCover(instance, required, std::move(cover), ctx.cancel_token());
  if (auto st = ctx.CheckCancelled(stages::kSelection); !st.ok()) return st;
  // The time limit covers the searches and the program together.
  const auto started = std::chrono::steady_clock::now();
  auto left_s = [&] {
    return o.mip_time_limit_s -
           std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  };
  bool search_time_limited = false;
  auto search = [&](uint64_t seed, double time_limit_s) -> absl::Status {
    const size_t before = cover.size();
    const auto search_started = std::chrono::steady_clock::now();
    IteratedSearchOptions io;
    io.seed = seed;
    io.max_work = o.search_work;
    io.time_limit_s = std::max(time_limit_s, 0.01);
    io.cancel = ctx.cancel_token();
    IteratedSearchResult r = IteratedCoverSearch(instance, required, std::move(cover), io);
    if (auto st = ctx.CheckCancelled(stages::kSelection); !st.ok()) return st;
    cover = std::move(r.chosen);
    search_time_limited = search_time_limited || r.time_limited;
    ctx.Log(LogLevel::kInfo,
            absl::StrFormat(
                "selection: iterated local search %d -> %d viewpoints in %d "
                "iterations, %.2g list entries, %.1f s%s",
                before, cover.size(), r.iterations, static_cast<double>(r.work),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - search_started)
                    .count(),
                r.time_limited ? " (stopped at its time limit)" : ""));
    // Then one stop fewer at a time, while the most the others can cover is enough: in what is
    // left of this search's time, at least a sixth of the limit, never past the limit.
    const auto descent_started = std::chrono::steady_clock::now();
    MaxCoverageOptions mo;
    mo.seed = seed;
    const double unused_s =
        time_limit_s - std::chrono::duration<double>(descent_started - search_started).count();
    mo.time_limit_s =
        std::max(std::min(std::max(unused_s, o.mip_time_limit_s / 6), left_s()), 0.01);
    mo.cancel = ctx.cancel_token();
    const size_t searched = cover.size();
    CoverDescent d = DescendByMaxCoverage(instance, required, std::move(cover), mo);
    if (auto st = ctx.CheckCancelled(stages::kSelection); !st.ok()) return st;
    cover = std::move(d.cover);
    search_time_limited = search_time_limited || d.time_limited;
    ctx.Log(LogLevel::kInfo,
            absl::StrFormat(
                "selection: max-coverage descent %d -> %d viewpoints%s, %.2g list entries, "
                "%.1f s%s",
                searched, cover.size(),
                d.near_miss.empty()
                    ? ""
                    : absl::StrFormat(" (the best %d found cover %d of the %d targets needed)",
                                      d.near_miss.size(), d.near_miss_covered, required),
                static_cast<double>(d.work),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - descent_started)
                    .count(),
                d.time_limited ? " (stopped at its time limit)" : ""));
    return absl::OkStatus();
  };
  if (auto st = search(o.seed, o.mip_time_limit_s / 3); !st.ok()) return st;
  ctx.Progress(stages::kSelection, 0.4);
  const size_t local_size = cover.size();
  Selection s;
  s.cover_groups = instance.group_count();
  if (instance.nonzeros() <= kMaxMipNonzeros) {
    MipOptions mo;
    mo.time_limit_s = std::max(left_s(), 0.1);
    mo.max_nodes = o.mip_max_nodes;
    mo.seed = o.seed;
    mo.cancel = ctx.cancel_token();
    auto mip = SolveCoverMip(instance, required, cover, mo);
    if (!mip.ok()) return mip.status();
    if (auto st = ctx.CheckCancelled(stages::kSelection); !st.ok()) return st;
    cover = mip->chosen;
    ctx.Log(
        LogLevel::kInfo,
        absl::StrFormat("selection: integer program of %d candidates x %d patterns, %d "
                        "rounds: LP %.2f, %d nodes, %d viewpoints (the local search "
                        "had %d); %.1f s reduce, %.1f s cover, %.1f s bound%s",
                        mip->columns, mip->rows, mip->rounds, mip->root_bound, mip->nodes,
                        mip->chosen.size(), local_size, mip->seconds_reduce, mip->seconds_mip,
                        mip->seconds_bound,
                        mip->cbc_skipped ? " (no CBC: the LP did not converge in its time)" : ""));
    s.lower_bound = static_cast<uint32_t>(std::max(0.0, mip->lower_bound));
    s.proven_optimal = mip->optimal;
    if (!mip->optimal && left_s() > 0) {
      // Unproven: the search goes on from the program's answer while time is left.
      if (auto st = search(o.seed + 1, left_s()); !st.ok()) return st;
      s.proven_optimal = cover.size() <= s.lower_bound;
    }
    if (!s.proven_optimal && (mip->time_limited || search_time_limited)) {
      const size_t above = cover.size() - std::min<size_t>(cover.size(), s.lower_bound);
      s.solver_note = absl::StrFormat(
          "the search stopped at its time limit (%g s, --mip-time-limit / mip_time_limit_s) at "
          "most %d stop%s above the fewest possible; a longer limit may find fewer, and a faster "
          "or less busy machine may find another plan",
          o.mip_time_limit_s, above, above == 1 ? "" : "s");
    } else if (s.proven_optimal && search_time_limited) {
      s.solver_note = absl::StrFormat(
          "the stop count is proven optimal, but the local search stopped at its time limit "
          "(%g s): which stops were chosen may differ on a faster or less busy machine",
          o.mip_time_limit_s);
    } else if (!s.proven_optimal && mip->node_limited) {
      s.solver_note =
          absl::StrFormat("the integer program stopped at its node limit (%d)", o.mip_max_nodes);
    }
  } else {
    // Counting bound: k viewpoints cover at most the k largest candidates' weights.
    std::vector<uint64_t> weight(instance.candidate_count, 0);
    for (uint32_t c = 0; c < instance.candidate_count; ++c) {
      for (uint32_t k = instance.candidate_start[c]; k < instance.candidate_start[c + 1]; ++k) {
        weight[c] += instance.group_weight[instance.candidate_groups[k]];
      }
    }
    std::sort(weight.begin(), weight.end(), std::greater<>());
    uint64_t sum = 0;
    uint32_t k = 0;
    while (sum < required && k < weight.size()) sum += weight[k++];
    s.lower_bound = k;
    if (cover.size() > k && left_s() > 0) {
      if (auto st = search(o.seed + 1, left_s()); !st.ok()) return st;
    }
    s.proven_optimal = k == cover.size();
    s.solver_note = absl::StrFormat(
        "the instance (%d candidate-pattern pairs) is over the integer program's limit (%d): "
        "the local searches only, and a counting bound%s",
        instance.nonzeros(), kMaxMipNonzeros,
        search_time_limited ? "; the search stopped at its time limit, so a faster or less busy "
                              "machine may find another plan"
                            : "");
  }
  ctx.Log(LogLevel::kInfo,
          absl::StrFormat("selection: %d observable targets in %d visibility patterns, %d "
                          "candidate-pattern pairs; %d viewpoints, at least %d%s",
                          instance.observable_weight, instance.group_count(), instance.nonzeros(),
                          cover.size(), s.lower_bound, s.proven_optimal ? " (optimal)" : ""));
  if (!s.solver_note.empty()) ctx.Warn("selection: " + s.solver_note);
  OrderByGain(instance, cover, s.rewards);
  s.chosen = std::move(cover);
  s.covered_mask.assign(targets, 0);
  for (uint32_t c : s.chosen) {
    for (uint32_t t : visible[c]) s.covered_mask[t] = 1;
  }
  return s;
}

}  // namespace

Selection SelectionOf(const Visible& visible, size_t targets, std::vector<uint32_t> chosen) {
  std::sort(chosen.begin(), chosen.end());
  chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
  Selection s;
  std::vector<char> taken(visible.size(), 0);
  s.covered_mask.assign(targets, 0);
  for (size_t round = 0; round < chosen.size(); ++round) {
    uint32_t best = 0, best_gain = 0;
    bool found = false;
    for (uint32_t c : chosen) {
      if (taken[c]) continue;
      uint32_t g = 0;
      for (uint32_t t : visible[c]) g += !s.covered_mask[t];
      if (!found || g > best_gain || (g == best_gain && c < best)) {
        best = c;
        best_gain = g;
        found = true;
      }
    }
    taken[best] = 1;
    s.chosen.push_back(best);
    s.rewards.push_back(best_gain);
    for (uint32_t t : visible[best]) s.covered_mask[t] = 1;
  }
  Finish(visible.Seen(targets), targets, s);
  return s;
}

absl::StatusOr<Selector> ParseSelector(const std::string& name) {
  if (name == "greedy") return Selector::kGreedy;
  if (name == "greedy_no_redundancy") return Selector::kGreedyNoRedundancy;
  if (name == "probabilistic") return Selector::kProbabilistic;
  if (name == "mip") return Selector::kMip;
  return absl::InvalidArgumentError("unknown selector '" + name +
                                    "' (known: mip, greedy, greedy_no_redundancy, probabilistic)");
}

const char* SelectorName(Selector s) {
  switch (s) {
    case Selector::kGreedy:
      return "greedy";
    case Selector::kGreedyNoRedundancy:
      return "greedy_no_redundancy";
    case Selector::kProbabilistic:
      return "probabilistic";
    case Selector::kMip:
      return "mip";
  }
  return "?";
}

absl::StatusOr<Selection> SelectViewpoints(const Visible& visible, size_t targets,
                                           const SelectionOptions& o, Context& ctx) {
  for (const auto& v : visible) {
    if (!v.empty() && v.back() >= targets) {
      return absl::InvalidArgumentError("a visible set names a target beyond the target count");
    }
  }
  Selection s;
  switch (o.selector) {
    case Selector::kGreedy:
      s = Greedy(visible, targets, o, /*drop_redundant=*/false, ctx);
      break;
    case Selector::kGreedyNoRedundancy:
      if (o.max_lost >= o.min_reward) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "max_lost (%d) must be below min_reward (%d), or every new viewpoint would be "
            "dropped as redundant at once",
            o.max_lost, o.min_reward));
      }
      s = Greedy(visible, targets, o, /*drop_redundant=*/true, ctx);
      break;
    case Selector::kProbabilistic: {
      if (!(o.lambda > 0) || !std::isfinite(o.lambda) || o.repetitions == 0) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "probabilistic selection needs lambda > 0 (got %g) and repetitions > 0", o.lambda));
      }
      const Inverted inverted(visible, targets);
      std::vector<Selection> runs(o.repetitions);
      ParallelFor(uint32_t{0}, o.repetitions, [&](uint32_t r) {
        runs[r] = ProbabilisticRun(visible, inverted, targets, o, o.seed + r, ctx);
      });
      size_t best = 0;
      std::vector<size_t> uncovered(runs.size());
      for (size_t r = 0; r < runs.size(); ++r) {
        uncovered[r] = std::count(runs[r].covered_mask.begin(), runs[r].covered_mask.end(), 0);
        const bool better =
            runs[r].chosen.size() < runs[best].chosen.size() ||
            (runs[r].chosen.size() == runs[best].chosen.size() && uncovered[r] < uncovered[best]);
        if (better) best = r;
      }
      s = std::move(runs[best]);
      break;
    }
    case Selector::kMip: {
      auto mip = MipSelect(visible, targets, o, ctx);
      if (!mip.ok()) return mip.status();
      s = std::move(*mip);
      break;
    }
  }
  if (auto st = ctx.CheckCancelled(stages::kSelection); !st.ok()) return st;
  const std::vector<char> seen = visible.Seen(targets);
  TopUp(visible, seen, o.coverage_target, s);
  Finish(seen, targets, s);
  return s;
}

}  // namespace covplan
