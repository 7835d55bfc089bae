#include "core/viewpoints/cover_instance.h"

#include <algorithm>
#include <cmath>

#include "absl/container/flat_hash_map.h"
#include "absl/container/inlined_vector.h"

namespace covplan {
namespace {

// 64-bit mix of a candidate list (splitmix64 finaliser per element).
uint64_t HashList(const uint32_t* begin, const uint32_t* end) {
  uint64_t h = 0x9E3779B97F4A7C15ull ^ static_cast<uint64_t>(end - begin);
  for (const uint32_t* p = begin; p != end; ++p) {
    uint64_t z = h + *p + 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    h = z ^ (z >> 31);
  }
  return h;
}

}  // namespace

CoverInstance BuildCoverInstance(const VisibilitySets& visible, size_t target_count) {
  CoverInstance out;
  out.candidate_count = static_cast<uint32_t>(visible.size());
  // Targets -> the candidates that see them (CSR, candidates ascending).
  std::vector<uint64_t> start(target_count + 1, 0);
  for (const auto& v : visible) {
    for (uint32_t t : v) ++start[t + 1];
  }
  for (size_t t = 1; t <= target_count; ++t) start[t] += start[t - 1];
  std::vector<uint32_t> ids(start[target_count]);
  {
    std::vector<uint64_t> fill(start.begin(), start.end() - 1);
    for (uint32_t c = 0; c < visible.size(); ++c) {
      for (uint32_t t : visible[c]) ids[fill[t]++] = c;
    }
  }
  // Groups: one per distinct candidate list, numbered by their first target.
  out.target_group.assign(target_count, CoverInstance::kNoGroup);
  absl::flat_hash_map<uint64_t, absl::InlinedVector<uint32_t, 1>> by_hash;
  std::vector<uint32_t> representative;
  for (uint32_t t = 0; t < target_count; ++t) {
    const uint32_t* b = ids.data() + start[t];
    const uint32_t* e = ids.data() + start[t + 1];
    if (b == e) continue;
    auto& groups = by_hash[HashList(b, e)];
    uint32_t found = CoverInstance::kNoGroup;
    for (uint32_t g : groups) {
      const uint32_t r = representative[g];
      if (std::equal(b, e, ids.data() + start[r], ids.data() + start[r + 1])) {
        found = g;
        break;
      }
    }
    if (found == CoverInstance::kNoGroup) {
      found = static_cast<uint32_t>(representative.size());
      representative.push_back(t);
      out.group_weight.push_back(0);
      groups.push_back(found);
    }
    out.target_group[t] = found;
    ++out.group_weight[found];
    ++out.observable_weight;
  }
  const size_t groups = representative.size();
  out.group_start.assign(groups + 1, 0);
  for (size_t g = 0; g < groups; ++g) {
    const uint32_t r = representative[g];
    out.group_start[g + 1] = out.group_start[g] + (start[r + 1] - start[r]);
  }
  out.group_candidates.resize(out.group_start[groups]);
  for (size_t g = 0; g < groups; ++g) {
    const uint32_t r = representative[g];
    std::copy(ids.begin() + start[r], ids.begin() + start[r + 1],
              out.group_candidates.begin() + out.group_start[g]);
  }
  // Candidates -> groups (ascending, as groups are visited in order).
  out.candidate_start.assign(out.candidate_count + 1, 0);
  for (uint32_t c : out.group_candidates) ++out.candidate_start[c + 1];
  for (size_t c = 1; c <= out.candidate_count; ++c) {
    out.candidate_start[c] += out.candidate_start[c - 1];
  }
  out.candidate_groups.resize(out.group_candidates.size());
  std::vector<uint32_t> fill(out.candidate_start.begin(), out.candidate_start.end() - 1);
  for (uint32_t g = 0; g < groups; ++g) {
    for (uint32_t k = out.group_start[g]; k < out.group_start[g + 1]; ++k) {
      out.candidate_groups[fill[out.group_candidates[k]]++] = g;
    }
  }
  return out;
}

uint64_t RequiredWeight(const CoverInstance& instance, double fraction) {
  const double wanted =
      std::ceil(fraction * static_cast<double>(instance.observable_weight) - 1e-9);
  return static_cast<uint64_t>(
      std::clamp(wanted, 0.0, static_cast<double>(instance.observable_weight)));
}

std::vector<char> CoveredGroups(const CoverInstance& instance,
                                const std::vector<uint32_t>& chosen) {
  std::vector<char> covered(instance.group_count(), 0);
  for (uint32_t c : chosen) {
    for (uint32_t k = instance.candidate_start[c]; k < instance.candidate_start[c + 1]; ++k) {
      covered[instance.candidate_groups[k]] = 1;
    }
  }
  return covered;
}

bool SeesAllGroupsOf(const CoverInstance& instance, uint32_t d, uint32_t c) {
  const auto db = instance.candidate_groups.begin() + instance.candidate_start[d];
  const auto de = instance.candidate_groups.begin() + instance.candidate_start[d + 1];
  auto it = db;
  for (uint32_t k = instance.candidate_start[c]; k < instance.candidate_start[c + 1]; ++k) {
    it = std::lower_bound(it, de, instance.candidate_groups[k]);  // both lists ascend
    if (it == de || *it != instance.candidate_groups[k]) return false;
  }
  return true;
}

uint64_t CoveredWeight(const CoverInstance& instance, const std::vector<uint32_t>& chosen) {
  const std::vector<char> covered = CoveredGroups(instance, chosen);
  uint64_t weight = 0;
  for (size_t g = 0; g < covered.size(); ++g) weight += covered[g] ? instance.group_weight[g] : 0;
  return weight;
}

}  // namespace covplan
