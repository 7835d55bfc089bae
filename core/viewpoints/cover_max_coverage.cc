#include "core/viewpoints/cover_max_coverage.h"

#include <algorithm>
#include <chrono>
#include <random>

#include "core/viewpoints/internal/cover_state.h"

namespace covplan {
namespace {

using internal::CoverState;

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

  // Fills gain_ with each candidate's weight on the groups `s` leaves uncovered; returns the
  // unselected candidate with the most (the lower index on ties), or -1 when none adds any.
  int64_t BestAddition(const CoverState& s) {
    std::fill(gain_.begin(), gain_.end(), 0);
    for (uint32_t g = 0; g < in_.group_count(); ++g) {
      if (s.count(g) != 0) continue;
      const auto cands = s.candidates(g);
      work_ += cands.size();
      for (uint32_t c : cands) gain_[c] += in_.group_weight[g];
    }
    int64_t best = -1;
    for (uint32_t c = 0; c < in_.candidate_count; ++c) {
      if (!s.selected(c) && gain_[c] > 0 && (best < 0 || gain_[c] > gain_[best])) best = c;
    }
    return best;
  }

  // Step 2: steepest swaps until a pass changes nothing (or the budget is spent).
  void Swaps(CoverState& s) {
    for (bool changed = true; changed && !Stopped();) {
      changed = false;
      for (uint32_t out : s.Chosen()) {
        if (Stopped()) return;
        const uint64_t before = s.covered();
        s.Remove(out);
        work_ += s.groups(out).size();
        const int64_t in = BestAddition(s);
        if (in >= 0 && in != out && s.covered() + gain_[in] > before) {
          s.Add(static_cast<uint32_t>(in));
          changed = true;
        } else {
          s.Add(out);
        }
      }
    }
  }

  // The candidates that see a group `s` leaves uncovered, ascending.
  std::vector<uint32_t> SeeingUncovered(const CoverState& s) {
    std::vector<char> mark(in_.candidate_count, 0);
    for (uint32_t g = 0; g < in_.group_count(); ++g) {
      if (s.count(g) != 0) continue;
      for (uint32_t c : s.candidates(g)) mark[c] = 1;
    }
    std::vector<uint32_t> out;
    for (uint32_t c = 0; c < in_.candidate_count; ++c) {
      if (mark[c] && !s.selected(c)) out.push_back(c);
    }
    return out;
  }

 private:
  const CoverInstance& in_;
  const MaxCoverageOptions& o_;
  const std::chrono::steady_clock::time_point deadline_;
  std::vector<uint64_t> gain_;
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
  CoverState s(in, start);
  while (s.size() > stops) {
    uint64_t least = UINT64_MAX;
    uint32_t drop = 0;
    for (uint32_t c : s.Chosen()) {
      const uint64_t own = s.Own(c);
      if (own < least) {
        least = own;
        drop = c;
      }
    }
    s.Remove(drop);
  }
  Search search(in, o, deadline);
  search.Swaps(s);
  std::vector<uint32_t> best = s.Chosen();
  uint64_t best_covered = s.covered();
  std::mt19937_64 rng(o.seed);
  for (int r = 0; r < o.restarts && !search.Stopped() && !best.empty(); ++r) {
    CoverState t(in, best);
    for (int k = 0; k < o.perturbation; ++k) {
      const std::vector<uint32_t> pool = search.SeeingUncovered(t);
      if (pool.empty()) break;
      const std::vector<uint32_t> chosen = t.Chosen();
      t.Remove(chosen[rng() % chosen.size()]);
      t.Add(pool[rng() % pool.size()]);
    }
    search.Swaps(t);
    if (t.covered() > best_covered) {
      best_covered = t.covered();
      best = t.Chosen();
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
