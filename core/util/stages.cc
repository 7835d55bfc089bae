#include "core/util/stages.h"

#include <algorithm>

namespace covplan::stages {

bool IsModelStage(std::string_view name) {
  return name == kCacheLoad || std::find(std::begin(kModelStages), std::end(kModelStages), name) !=
                                   std::end(kModelStages);
}

double PlanFractionDone(std::string_view name, double fraction) {
  fraction = std::clamp(fraction, 0.0, 1.0);
  if (name == kSweep) return fraction;
  double before = 0;
  for (const PlanStage& s : kPlanStages) {
    if (s.name == name) return before + fraction * s.share;
    before += s.share;
  }
  return 0;
}

}  // namespace covplan::stages
