#include "core/model/target_orientation.h"

namespace covplan {

OrientationCounts OrientTargetNormals(const DistanceField& field, double probe_m,
                                      std::vector<TargetPoint>& targets) {
  OrientationCounts counts;
  const float step = static_cast<float>(probe_m);
  for (auto& t : targets) {
    float front = 0, back = 0;
    if (!field.Distance(t.position + step * t.normal, &front) ||
        !field.Distance(t.position - step * t.normal, &back)) {
      continue;
    }
    if (front < 0 && back > 0) {
      t.normal = -t.normal;
      ++counts.flipped;
    } else if (front > 0 && back > 0) {
      t.normal.setZero();
      ++counts.two_sided;
    }
  }
  return counts;
}

}  // namespace covplan
