// Local search for minimum partial set cover on a CoverInstance: the selection every solver
// starts from, and the whole answer when an instance is too large for the integer program.
//
//   GreedyCover     lazy greedy (largest uncovered weight first, the lower index on ties) from
//                   `chosen` until `required` weight is covered or no candidate adds any.
//   ImproveCover    repeats, until neither changes the selection:
//                     redundancy removal  drop the selected candidate whose own weight (groups
//                                         nobody else selected covers) is smallest while the
//                                         rest still cover `required`;
//                     2-for-1 swaps       for two selected candidates that share a group, a
//                                         third that covers enough of what both alone cover.
//                   Every move keeps coverage >= required and lowers the count, so it ends.
//
// Deterministic: no random choice; the same input gives the same selection. Pure functions.
#ifndef COVPLAN_CORE_VIEWPOINTS_COVER_LOCAL_SEARCH_H_
#define COVPLAN_CORE_VIEWPOINTS_COVER_LOCAL_SEARCH_H_

#include <atomic>
#include <cstdint>
#include <vector>

#include "core/viewpoints/cover_instance.h"

namespace covplan {

std::vector<uint32_t> GreedyCover(const CoverInstance& instance, uint64_t required,
                                  std::vector<uint32_t> chosen);

// `cancel` (may be null) is read between moves; a cancelled search returns what it has.
std::vector<uint32_t> ImproveCover(const CoverInstance& instance, uint64_t required,
                                   std::vector<uint32_t> chosen,
                                   const std::atomic<bool>* cancel = nullptr);

// `chosen` reordered greedily (each next the one adding the most weight to those before it,
// the lower index on ties), with the weight each adds: the selection order a plan reports.
void OrderByGain(const CoverInstance& instance, std::vector<uint32_t>& chosen,
                 std::vector<uint32_t>& gains);

}  // namespace covplan

#endif  // COVPLAN_CORE_VIEWPOINTS_COVER_LOCAL_SEARCH_H_
