// SlabCull: the floor slabs between storeys, found once per reward computation (four vertical
// rays per 0.5 m column and boundary), so a candidate's reward
// skips the target cells of other storeys behind a closed slab without casting a ray
// (issue 21: work that grows with the floor area, not with area × storeys).
//
// For each boundary between consecutive storeys (the upper storey's floor height z_s), the
// band [z_s - band_below_m, z_s + band_above_m] is probed by vertical rays on a grid of
// probe_m over the targets' footprint; a column of column_m is closed when every probe in it
// meets a surface within the band. A segment that crosses the whole band within closed columns
// meets that surface (the slab's upper or lower face): between its ends the segment's height
// passes from below the band to above it, and every vertical line it passes over has a surface
// in between. A cell is hidden from a sensor when some boundary's band lies between them and
// every column its segments cross the band in is closed.
//
// Not exact: openings narrower than probe_m between probes, and slabs stepped within the band
// so a slanted segment slips between two faces, are taken as closed. The reward stage's cull
// measures the loss against the exact chain (bench/cull_bench.cc).
//
// Immutable after construction; safe to query from several threads.
#ifndef COVPLAN_CORE_VIEWPOINTS_SLAB_CULL_H_
#define COVPLAN_CORE_VIEWPOINTS_SLAB_CULL_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/model/ray_scene.h"
#include "core/model/storey_detector.h"

namespace covplan {

struct SlabCullOptions {
  double column_m = 0.5;
  double probe_m = 0.25;
  double band_below_m = 0.6;  // below the upper storey's floor: the slab and its ceiling face
  double band_above_m = 0.3;  // above it: a floor finish, a raised floor
};

class SlabCull {
 public:
  // Columns over the footprint [min_xy, max_xy] (the model's box); no boundary for fewer than
  // two storeys.
  SlabCull(const RayScene& rays, const std::vector<StoreyLevel>& storeys,
           const Eigen::Vector2d& min_xy, const Eigen::Vector2d& max_xy,
           const SlabCullOptions& options = {});

  // True when the box [lo, hi] is hidden from the sensor at p by a closed slab.
  bool Hides(const Eigen::Vector3f& p, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) const;

  size_t boundary_count() const { return boundaries_.size(); }
  // The share of the footprint's columns closed at boundary b.
  double ClosedShare(size_t b) const;
  uint64_t probe_rays() const { return probe_rays_; }

 private:
  struct Boundary {
    float z_lo, z_hi;
    std::vector<uint8_t> closed;  // per column, x fastest
  };
  bool Closed(const Boundary& b, double x0, double x1, double y0, double y1) const;

  double min_x_ = 0, min_y_ = 0, column_m_ = 0.5;
  int nx_ = 0, ny_ = 0;
  std::vector<Boundary> boundaries_;
  uint64_t probe_rays_ = 0;
};

}  // namespace covplan

#endif  // COVPLAN_CORE_VIEWPOINTS_SLAB_CULL_H_
