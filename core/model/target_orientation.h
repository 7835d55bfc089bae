// Orients each target's normal toward free space with the distance field, so the back-face
// test (paper §III-C) works on real BIM exports: faces wound the wrong way get flipped, and
// surfaces with free space on both sides (double-sided sheets, e.g. the Willow Garage walls
// modelled as two coincident faces) become two-sided (normal zero: visible from both sides).
//
// Probe: signed distance at p ± probe_m·n. (+, −): keep; (−, +): flip; (+, +): two-sided;
// otherwise (inside solid on both sides, or outside the band): keep the winding's normal.
#ifndef COVPLAN_CORE_MODEL_TARGET_ORIENTATION_H_
#define COVPLAN_CORE_MODEL_TARGET_ORIENTATION_H_

#include <vector>

#include "core/model/distance_field.h"
#include "core/model/target_set.h"

namespace covplan {

struct OrientationCounts {
  size_t flipped = 0;
  size_t two_sided = 0;
};

OrientationCounts OrientTargetNormals(const DistanceField& field, double probe_m,
                                      std::vector<TargetPoint>& targets);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_TARGET_ORIENTATION_H_
