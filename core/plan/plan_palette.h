// The colours of a plan's outputs (storey maps, plan.glb, the viewer), one palette so a red
// point means the same in every one of them. The floor colours are storey_map.h's.
#ifndef COVPLAN_CORE_PLAN_PLAN_PALETTE_H_
#define COVPLAN_CORE_PLAN_PLAN_PALETTE_H_

#include "core/util/image.h"

namespace covplan {

inline constexpr Rgb kRoute = {30, 80, 230};
inline constexpr Rgb kStop = {240, 130, 0};
inline constexpr Rgb kCovered = {40, 160, 70};     // seen by a chosen stop (plan.glb)
inline constexpr Rgb kUncovered = {220, 20, 20};   // seen by a candidate, but not covered
inline constexpr Rgb kUnseen = {240, 150, 190};    // seen by no candidate at all
inline constexpr Rgb kUnseenDot = {215, 90, 160};  // its dot pattern on the maps
inline constexpr Rgb kStoreyChange = {130, 40, 170};
inline constexpr Rgb kBuilding = {200, 200, 205};  // the model's surfaces (plan.glb)
inline constexpr Rgb kText = {20, 20, 20};
inline constexpr Rgb kMuted = {110, 110, 110};
inline constexpr Rgb kWhite = {255, 255, 255};

}  // namespace covplan

#endif  // COVPLAN_CORE_PLAN_PLAN_PALETTE_H_
