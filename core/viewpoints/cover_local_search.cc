#include "core/viewpoints/cover_local_search.h"

#include <algorithm>
#include <queue>

#include "core/viewpoints/internal/cover_state.h"

namespace covplan {
namespace {

using internal::CoverState;

bool Cancelled(const std::atomic<bool>* cancel) {
  return cancel != nullptr && cancel->load(std::memory_order_relaxed);
}

// One 2-for-1 swap, the first found in (a, b) order; false when there is none.
bool SwapTwoForOne(CoverState& s, const CoverInstance& in, uint64_t required,
                   const std::atomic<bool>* cancel) {
  const std::vector<uint32_t> chosen = s.Chosen();
  const uint64_t slack = s.covered() - required;
  std::vector<uint64_t> score(in.candidate_count, 0);
  std::vector<uint32_t> lost, touched, partners;
  for (uint32_t a : chosen) {
    if (Cancelled(cancel)) return false;
    // Partners: selected candidates after a that share a group with it.
    partners.clear();
    for (uint32_t g : s.groups(a)) {
      if (s.count(g) < 2) continue;
      for (uint32_t b : s.candidates(g)) {
        if (b > a && s.selected(b)) partners.push_back(b);
      }
    }
    std::sort(partners.begin(), partners.end());
    partners.erase(std::unique(partners.begin(), partners.end()), partners.end());
    for (uint32_t b : partners) {
      // The groups only a and b cover: lost if both go (a merge of their sorted lists).
      lost.clear();
      uint64_t lost_weight = 0;
      const auto ga = s.groups(a), gb = s.groups(b);
      const uint32_t *i = ga.begin(), *j = gb.begin();
      while (i != ga.end() || j != gb.end()) {
        uint32_t g, k = 1;
        if (j == gb.end() || (i != ga.end() && *i < *j)) {
          g = *i++;
        } else if (i == ga.end() || *j < *i) {
          g = *j++;
        } else {
          g = *i++;
          ++j;
          k = 2;
        }
        if (s.count(g) == k) {
          lost.push_back(g);
          lost_weight += in.group_weight[g];
        }
      }
      if (lost_weight <= slack) continue;  // redundancy removal's case, not a swap's
      const uint64_t need = lost_weight - slack;
      uint64_t best_score = 0;
      uint32_t best = 0;
      touched.clear();
      for (uint32_t g : lost) {
        for (uint32_t c : s.candidates(g)) {
          if (s.selected(c)) continue;
          if (score[c] == 0) touched.push_back(c);
          score[c] += in.group_weight[g];
          if (score[c] > best_score || (score[c] == best_score && c < best)) {
            best_score = score[c];
            best = c;
          }
        }
      }
      for (uint32_t c : touched) score[c] = 0;
      if (best_score >= need) {
        s.Remove(a);
        s.Remove(b);
        s.Add(best);
        return true;
      }
    }
  }
  return false;
}

}  // namespace

std::vector<uint32_t> GreedyCover(const CoverInstance& instance, uint64_t required,
                                  std::vector<uint32_t> chosen) {
  CoverState s(instance, chosen);
  using Entry = std::pair<uint64_t, int64_t>;  // (gain, -index)
  std::priority_queue<Entry> heap;
  for (uint32_t c = 0; c < instance.candidate_count; ++c) {
    if (!s.selected(c)) heap.push({s.Gain(c), -int64_t{c}});
  }
  while (s.covered() < required && !heap.empty()) {
    const auto [stale, neg] = heap.top();
    heap.pop();
    const auto c = static_cast<uint32_t>(-neg);
    const uint64_t g = s.Gain(c);
    if (g == 0) continue;
    if (g != stale) {
      heap.push({g, neg});
      continue;
    }
    s.Add(c);
    chosen.push_back(c);
  }
  return chosen;
}

std::vector<uint32_t> ImproveCover(const CoverInstance& instance, uint64_t required,
                                   std::vector<uint32_t> chosen, const std::atomic<bool>* cancel) {
  CoverState s(instance, chosen);
  if (s.covered() < required) return s.Chosen();  // the caller's cover is short: as it is
  while (!Cancelled(cancel)) {
    if (s.RemoveOneRedundant(required) >= 0) continue;
    if (!SwapTwoForOne(s, instance, required, cancel)) break;
  }
  return s.Chosen();
}

void OrderByGain(const CoverInstance& instance, std::vector<uint32_t>& chosen,
                 std::vector<uint32_t>& gains) {
  CoverState s(instance, {});
  std::vector<uint32_t> left = chosen;
  std::sort(left.begin(), left.end());
  chosen.clear();
  gains.clear();
  while (!left.empty()) {
    size_t best = 0;
    uint64_t best_gain = 0;
    for (size_t k = 0; k < left.size(); ++k) {
      const uint64_t g = s.Gain(left[k]);
      if (g > best_gain) {
        best_gain = g;
        best = k;
      }
    }
    s.Add(left[best]);
    chosen.push_back(left[best]);
    gains.push_back(static_cast<uint32_t>(best_gain));
    left.erase(left.begin() + static_cast<ptrdiff_t>(best));
  }
}

}  // namespace covplan
