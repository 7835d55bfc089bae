// Label placement for the storey maps: each label goes next to its marker where it overlaps no
// label placed before it and no marker; where the eight places around the marker are taken, on
// rings farther out (drawn with a leader line to the marker). Greedy, in the given order
// (the stops' visiting order), deterministic.
#ifndef COVPLAN_CORE_PLAN_INTERNAL_LABEL_PLACEMENT_H_
#define COVPLAN_CORE_PLAN_INTERNAL_LABEL_PLACEMENT_H_

#include <vector>

namespace covplan::internal {

struct Box {
  double x = 0, y = 0, w = 0, h = 0;  // top-left corner and size, pixels
  bool Overlaps(const Box& o) const {
    return x < o.x + o.w && o.x < x + w && y < o.y + o.h && o.y < y + h;
  }
};

struct LabelRequest {
  double anchor_x = 0, anchor_y = 0;  // the marker's centre
  double w = 0, h = 0;                // the label's size
};

struct PlacedLabel {
  Box box;
  bool leader = false;    // placed away from its marker: draw a line to it
  bool overlaps = false;  // no free place was found: it overlaps something
};

// Markers are discs of marker_radius around every anchor; labels stay within bounds.
std::vector<PlacedLabel> PlaceLabels(const std::vector<LabelRequest>& labels, double marker_radius,
                                     const Box& bounds);

}  // namespace covplan::internal

#endif  // COVPLAN_CORE_PLAN_INTERNAL_LABEL_PLACEMENT_H_
