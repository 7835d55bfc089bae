// The set-cover instance the selectors solve, reduced: targets seen by exactly the same
// candidates are one row (a group) weighted by its target count, so a million targets become
// the few thousand distinct visibility patterns the candidates make. Targets no candidate sees
// belong to no group. Covering a group covers all of its targets, so any selection has the same
// coverage on the instance as on the targets.
//
// Immutable once built; safe to read from several threads.
#ifndef COVPLAN_CORE_VIEWPOINTS_COVER_INSTANCE_H_
#define COVPLAN_CORE_VIEWPOINTS_COVER_INSTANCE_H_

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/viewpoints/visibility_sets.h"

namespace covplan {

struct CoverInstance {
  static constexpr uint32_t kNoGroup = 0xFFFFFFFFu;

  uint32_t candidate_count = 0;
  uint64_t observable_weight = 0;      // targets some candidate sees (the groups' weights)
  std::vector<uint32_t> group_weight;  // targets per group
  std::vector<uint32_t> target_group;  // per target: its group, or kNoGroup (unseen)
  // CSR both ways: the candidates that see group g are group_candidates[group_start[g] ..
  // group_start[g + 1]), ascending; the groups candidate c sees are candidate_groups[
  // candidate_start[c] .. candidate_start[c + 1]), ascending.
  std::vector<uint32_t> group_start, group_candidates;
  std::vector<uint32_t> candidate_start, candidate_groups;

  size_t group_count() const { return group_weight.size(); }
  size_t nonzeros() const { return group_candidates.size(); }
};

// visible[c] = sorted ids of the targets candidate c sees, each < target_count (checked by the
// caller). Groups are numbered by their first target, so the instance does not depend on the
// order of the hashing.
CoverInstance BuildCoverInstance(const VisibilitySets& visible, size_t target_count);

// The weight a selection needs to cover `fraction` of the observable targets:
// ceil(fraction × observable), at most the observable weight.
uint64_t RequiredWeight(const CoverInstance& instance, double fraction);

// Which groups a selection (candidate indices) covers, per group.
std::vector<char> CoveredGroups(const CoverInstance& instance, const std::vector<uint32_t>& chosen);

// Whether candidate `d` sees every group candidate `c` sees (c's groups a subset of d's).
bool SeesAllGroupsOf(const CoverInstance& instance, uint32_t d, uint32_t c);

// Covered weight of a selection (candidate indices) on the instance.
uint64_t CoveredWeight(const CoverInstance& instance, const std::vector<uint32_t>& chosen);

}  // namespace covplan

#endif  // COVPLAN_CORE_VIEWPOINTS_COVER_INSTANCE_H_
