#include "core/viewpoints/cover_max_coverage.h"

#include <algorithm>
#include <chrono>
#include <memory>
#include <random>

#include "core/viewpoints/internal/cover_state.h"

namespace covplan {
namespace {

using internal::CoverState;

// The searches of one MaxCoverageSelection: a selection, the groups it leaves uncovered (kept
// as it changes, so no move scans all groups) and the budget. Every list visited counts as
// work, so the budget bounds the time too.
class Search {
 public:
  Search(const CoverInstance& in, const MaxCoverageOptions& o,
         std::chrono::steady_clock::time_point deadline)
      : in_(in), o_(o), deadline_(deadline), gain_(in.candidate_count, 0) {}

  bool Stopped() {
    if (o_.max_work > 0 && work_ >= o_.max_work) return true;
    if (o_.cancel != nullptr && o_.cancel->load(std::memory_order_relaxed)) return true;
    if (o_.time_limit_s > 0 && std::chrono::steady_clock::now() > deadline_) {
      time_limited_ = true;
      return true;
    }
    return false;
  }
  uint64_t work() const { return work_; }
  bool time_limited() const { return time_limited_; }

  // The selection's state, copied from `chosen`: the one scan of all groups.
  void Reset(const std::vector<uint32_t>& chosen) {
    s_ = std::make_unique<CoverState>(in_, chosen);
    work_ += in_.group_count() + in_.candidate_count;
    for (uint32_t c : chosen) work_ += s_->groups(c).size();
    uncovered_.clear();
    for (uint32_t g = 0; g < in_.group_count(); ++g) {
      if (s_->count(g) == 0) uncovered_.push_back(g);
    }
  }
  const CoverState& state() const { return *s_; }
  std::vector<uint32_t> Chosen() {
    work_ += in_.candidate_count;
    return s_->Chosen();
  }

  // Step 1: drops the selected candidate with the least own weight (the lower index on ties).
  void DropOne() {
    uint64_t least = UINT64_MAX;
    uint32_t drop = 0;
    for (uint32_t c : Chosen()) {
      work_ += s_->groups(c).size();
      const uint64_t own = s_->Own(c);
      if (own < least) {
        least = own;
        drop = c;
      }
    }
    Remove(drop);
  }

  // Step 2: steepest swaps until a pass changes nothing (or the budget is spent).
  void Swaps() {
    for (bool changed = true; changed && !Stopped();) {
      changed = false;
      for (uint32_t out : Chosen()) {
        if (Stopped()) return;
        const uint64_t before = s_->covered();
        const size_t uncovered_before = uncovered_.size();
        Remove(out);
        const int64_t in = BestAddition();
        if (in >= 0 && in != out && s_->covered() + gain_[in] > before) {
          Add(static_cast<uint32_t>(in));
          changed = true;
        } else {
          // Undone: out's groups that Remove appended come off the end again.
          s_->Add(out);
          work_ += s_->groups(out).size();
          uncovered_.resize(uncovered_before);
        }
        for (uint32_t c : touched_) gain_[c] = 0;
      }
    }
  }

  // Step 3's move: a selected candidate drawn at random for one drawn at random among those
  // that see an uncovered group; false when none does.
  bool Perturb(std::mt19937_64& rng) {
    std::vector<uint32_t> pool;
    for (uint32_t g : uncovered_) {
      const auto cands = s_->candidates(g);
      work_ += cands.size();
      for (uint32_t c : cands) {
        if (!s_->selected(c)) pool.push_back(c);
      }
    }
    if (pool.empty()) return false;
    std::sort(pool.begin(), pool.end());
    pool.erase(std::unique(pool.begin(), pool.end()), pool.end());
    const std::vector<uint32_t> chosen = Chosen();
    Remove(chosen[rng() % chosen.size()]);
    Add(pool[rng() % pool.size()]);
    return true;
  }

 private:
  // Appends the groups that c alone covered to uncovered_.
  void Remove(uint32_t c) {
    s_->Remove(c);
    for (uint32_t g : s_->groups(c)) {
      if (s_->count(g) == 0) uncovered_.push_back(g);
    }
    work_ += s_->groups(c).size();
  }
  void Add(uint32_t c) {
    s_->Add(c);
    work_ += s_->groups(c).size() + uncovered_.size();
    std::erase_if(uncovered_, [&](uint32_t g) { return s_->count(g) != 0; });
  }

  // gain_ for the candidates that see an uncovered group (touched_, reset by the caller); the
  // unselected one with the most (the lower index on ties), or -1 when none adds any.
  int64_t BestAddition() {
    touched_.clear();
    for (uint32_t g : uncovered_) {
      const auto cands = s_->candidates(g);
      work_ += cands.size() + 1;
      for (uint32_t c : cands) {
        if (gain_[c] == 0) touched_.push_back(c);
        gain_[c] += in_.group_weight[g];
      }
    }
    int64_t best = -1;
    for (uint32_t c : touched_) {
      if (s_->selected(c)) continue;
      if (best < 0 || gain_[c] > gain_[best] || (gain_[c] == gain_[best] && c < best)) best = c;
    }
    return best;
  }

  const CoverInstance& in_;
  const MaxCoverageOptions& o_;
  const std::chrono::steady_clock::time_point deadline_;
  std::unique_ptr<CoverState> s_;
  std::vector<uint32_t> uncovered_;  // groups s_ leaves uncovered, in no particular order
  std::vector<uint64_t> gain_;       // zero except for touched_ during a move
  std::vector<uint32_t> touched_;
  uint64_t work_ = 0;
  bool time_limited_ = false;
};

std::chrono::steady_clock::time_point DeadlineOf(const MaxCoverageOptions& o) {
  return std::chrono::steady_clock::now() +
         std::chrono::duration_cast<std::chrono::steady_clock::duration>(
             std::chrono::duration<double>(std::max(o.time_limit_s, 0.0)));
}

MaxCoverageResult Select(const CoverInstance& in, const std::vector<uint32_t>& start, size_t stops,
                         const MaxCoverageOptions& o,
                         std::chrono::steady_clock::time_point deadline) {
  Search search(in, o, deadline);
  search.Reset(start);
  while (search.state().size() > stops) search.DropOne();
  search.Swaps();
  std::vector<uint32_t> best = search.Chosen();
  uint64_t best_covered = search.state().covered();
  std::mt19937_64 rng(o.seed);
  for (int r = 0; r < o.restarts && !search.Stopped() && !best.empty(); ++r) {
    search.Reset(best);
    for (int k = 0; k < o.perturbation; ++k) {
      if (!search.Perturb(rng)) break;
    }
    search.Swaps();
    if (search.state().covered() > best_covered) {
      best_covered = search.state().covered();
      best = search.Chosen();
    }
  }
  return {std::move(best), best_covered, search.work(), search.time_limited()};
}

}  // namespace

MaxCoverageResult MaxCoverageSelection(const CoverInstance& in, const std::vector<uint32_t>& start,
                                       size_t stops, const MaxCoverageOptions& o) {
  return Select(in, start, stops, o, DeadlineOf(o));
}

CoverDescent DescendByMaxCoverage(const CoverInstance& in, uint64_t required,
                                  std::vector<uint32_t> cover, const MaxCoverageOptions& o) {
  CoverDescent d;
  std::sort(cover.begin(), cover.end());
  cover.erase(std::unique(cover.begin(), cover.end()), cover.end());
  d.cover = std::move(cover);
  if (CoveredWeight(in, d.cover) < required) return d;
  const auto deadline = DeadlineOf(o);
  MaxCoverageOptions step = o;
  while (!d.cover.empty()) {
    step.seed = o.seed + static_cast<uint64_t>(d.steps);
    MaxCoverageResult r = Select(in, d.cover, d.cover.size() - 1, step, deadline);
    d.work += r.work;
    d.time_limited = d.time_limited || r.time_limited;
    if (r.covered < required) {
      d.near_miss = std::move(r.chosen);
      d.near_miss_covered = r.covered;
      break;
    }
    d.cover = std::move(r.chosen);
    ++d.steps;
    if (r.time_limited || (o.cancel != nullptr && o.cancel->load(std::memory_order_relaxed))) {
      break;
    }
  }
  return d;
}

}  // namespace covplan
