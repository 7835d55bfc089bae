// A selection on a CoverInstance with, per group, how many selected candidates cover it: the
// state the local searches (cover_local_search.h, cover_iterated_search.h) move in. Add, Remove,
// Own and Gain cost the size of the candidate's group list; Chosen and RemoveOneRedundant scan
// every candidate.
//
// Not thread-safe; refers to the instance, which must outlive it.
#ifndef COVPLAN_CORE_VIEWPOINTS_INTERNAL_COVER_STATE_H_
#define COVPLAN_CORE_VIEWPOINTS_INTERNAL_COVER_STATE_H_

#include <cstdint>
#include <vector>

#include "core/viewpoints/cover_instance.h"

namespace covplan::internal {

class CoverState {
 public:
  CoverState(const CoverInstance& instance, const std::vector<uint32_t>& chosen)
      : in_(instance), count_(instance.group_count(), 0), selected_(instance.candidate_count, 0) {
    for (uint32_t c : chosen) {
      if (!selected_[c]) Add(c);
    }
  }
  void Add(uint32_t c) {
    selected_[c] = 1;
    ++size_;
    for (uint32_t g : groups(c)) {
      if (count_[g]++ == 0) covered_ += in_.group_weight[g];
    }
  }
  void Remove(uint32_t c) {
    selected_[c] = 0;
    --size_;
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
  // Weight c would add.
  uint64_t Gain(uint32_t c) const {
    uint64_t w = 0;
    for (uint32_t g : groups(c)) w += count_[g] == 0 ? in_.group_weight[g] : 0;
    return w;
  }
  // Drops the selected candidate with the least own weight while the rest cover `required`
  // (the lower index on ties); returns it, or -1 when none can go.
  int64_t RemoveOneRedundant(uint64_t required) {
    uint64_t best_own = UINT64_MAX;
    int64_t best = -1;
    for (uint32_t c = 0; c < selected_.size(); ++c) {
      if (!selected_[c]) continue;
      const uint64_t own = Own(c);
      if (covered_ - own >= required && own < best_own) {
        best_own = own;
        best = c;
      }
    }
    if (best >= 0) Remove(static_cast<uint32_t>(best));
    return best;
  }

  struct Span {
    const uint32_t* b;
    const uint32_t* e;
    const uint32_t* begin() const { return b; }
    const uint32_t* end() const { return e; }
    size_t size() const { return static_cast<size_t>(e - b); }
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
  size_t size() const { return size_; }
  std::vector<uint32_t> Chosen() const {
    std::vector<uint32_t> out;
    out.reserve(size_);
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
  size_t size_ = 0;
};

}  // namespace covplan::internal

#endif  // COVPLAN_CORE_VIEWPOINTS_INTERNAL_COVER_STATE_H_
