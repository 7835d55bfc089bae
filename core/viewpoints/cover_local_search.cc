#include "core/viewpoints/cover_local_search.h"

#include <algorithm>
#include <queue>

namespace covplan {
namespace {

// Selected candidates and how often each group is covered by them.
class CoverState {
 public:
  CoverState(const CoverInstance& instance, const std::vector<uint32_t>& chosen)
      : in_(instance), count_(instance.group_count(), 0), selected_(instance.candidate_count, 0) {
    for (uint32_t c : chosen) Add(c);
  }
  void Add(uint32_t c) {
    selected_[c] = 1;
    for (uint32_t g : groups(c)) {
      if (count_[g]++ == 0) covered_ += in_.group_weight[g];
    }
  }
  void Remove(uint32_t c) {
    selected_[c] = 0;
    for (uint32_t g : groups(c)) {
      if (--count_[g] == 0) covered_ -= in_.group_weight[g];
    }
  }
  // Weight only c covers among the selected.
  uint64_t Own(uint32_t c) const {
    uint64_t w = 0;
    for (uint32_t g : groups(c)) w += count_[g] == 1 ? in_.group_weight[g] : 0;
    return w;
  }
  uint64_t Gain(uint32_t c) const {
    uint64_t w = 0;
    for (uint32_t g : groups(c)) w += count_[g] == 0 ? in_.group_weight[g] : 0;
    return w;
  }
  struct Span {
    const uint32_t* b;
    const uint32_t* e;
    const uint32_t* begin() const { return b; }
    const uint32_t* end() const { return e; }
  };
  Span groups(uint32_t c) const {
    return {in_.candidate_groups.data() + in_.candidate_start[c],
            in_.candidate_groups.data() + in_.candidate_start[c + 1]};
  }
  Span candidates(uint32_t g) const {
    return {in_.group_candidates.data() + in_.group_start[g],
            in_.group_candidates.data() + in_.group_start[g + 1]};
  }
  uint32_t count(uint32_t g) const { return count_[g]; }
  bool selected(uint32_t c) const { return selected_[c] != 0; }
  uint64_t covered() const { return covered_; }
  std::vector<uint32_t> Chosen() const {
    std::vector<uint32_t> out;
    for (uint32_t c = 0; c < selected_.size(); ++c) {
      if (selected_[c]) out.push_back(c);
    }
    return out;
  }

 private:
  const CoverInstance& in_;
  std::vector<uint32_t> count_;
  std::vector<char> selected_;
  uint64_t covered_ = 0;
};

bool Cancelled(const std::atomic<bool>* cancel) {
  return cancel != nullptr && cancel->load(std::memory_order_relaxed);
}

// Drops the selected candidate with the least own weight while coverage stays >= required.
bool RemoveOneRedundant(CoverState& s, uint64_t required) {
  uint64_t best_own = UINT64_MAX;
  uint32_t best = 0;
  for (uint32_t c : s.Chosen()) {
    const uint64_t own = s.Own(c);
    if (s.covered() - own >= required && own < best_own) {
      best_own = own;
      best = c;
    }
  }
  if (best_own == UINT64_MAX) return false;
  s.Remove(best);
  return true;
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
    if (RemoveOneRedundant(s, required)) continue;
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
