#include "core/plan/internal/label_placement.h"

#include <algorithm>
#include <cmath>

namespace covplan::internal {

std::vector<PlacedLabel> PlaceLabels(const std::vector<LabelRequest>& labels, double marker_radius,
                                     const Box& bounds) {
  std::vector<Box> markers;
  markers.reserve(labels.size());
  for (const LabelRequest& l : labels) {
    markers.push_back({l.anchor_x - marker_radius, l.anchor_y - marker_radius, 2 * marker_radius,
                       2 * marker_radius});
  }
  std::vector<PlacedLabel> placed;
  placed.reserve(labels.size());
  auto free = [&](const Box& b) {
    if (b.x < bounds.x || b.y < bounds.y || b.x + b.w > bounds.x + bounds.w ||
        b.y + b.h > bounds.y + bounds.h) {
      return false;
    }
    for (const Box& m : markers) {
      if (b.Overlaps(m)) return false;
    }
    for (const PlacedLabel& p : placed) {
      if (b.Overlaps(p.box)) return false;
    }
    return true;
  };
  for (const LabelRequest& l : labels) {
    const double gap = marker_radius + 1;
    // The eight places touching the marker: right, above right, above, ... (a label's box
    // around its anchor side).
    const double ax = l.anchor_x, ay = l.anchor_y;
    const Box near[8] = {{ax + gap, ay - l.h / 2, l.w, l.h},
                         {ax + gap * 0.7, ay - gap * 0.7 - l.h, l.w, l.h},
                         {ax - l.w / 2, ay - gap - l.h, l.w, l.h},
                         {ax - gap * 0.7 - l.w, ay - gap * 0.7 - l.h, l.w, l.h},
                         {ax - gap - l.w, ay - l.h / 2, l.w, l.h},
                         {ax - gap * 0.7 - l.w, ay + gap * 0.7, l.w, l.h},
                         {ax - l.w / 2, ay + gap, l.w, l.h},
                         {ax + gap * 0.7, ay + gap * 0.7, l.w, l.h}};
    PlacedLabel result;
    bool done = false;
    for (const Box& b : near) {
      if (free(b)) {
        result.box = b;
        done = true;
        break;
      }
    }
    // Rings farther out, 24 directions each, with a leader line.
    for (int ring = 1; ring <= 8 && !done; ++ring) {
      const double r = gap + ring * (l.h + 2);
      for (int k = 0; k < 24 && !done; ++k) {
        const double a = k * 6.283185307179586 / 24;
        const double cx = ax + r * std::cos(a), cy = ay - r * std::sin(a);
        const Box b{cx - l.w / 2, cy - l.h / 2, l.w, l.h};
        if (free(b)) {
          result.box = b;
          result.leader = true;
          done = true;
        }
      }
    }
    if (!done) {  // next to the marker, moved into the bounds where it fits
      result.box = near[0];
      result.box.x = std::max(bounds.x, std::min(result.box.x, bounds.x + bounds.w - l.w));
      result.box.y = std::max(bounds.y, std::min(result.box.y, bounds.y + bounds.h - l.h));
      result.overlaps = true;
    }
    placed.push_back(result);
  }
  return placed;
}

}  // namespace covplan::internal
