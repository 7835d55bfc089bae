#include "core/viewpoints/slab_cull.h"

#include <algorithm>
#include <cmath>

#include "core/util/parallel_for.h"

namespace covplan {

SlabCull::SlabCull(const RayScene& rays, const std::vector<StoreyLevel>& storeys,
                   const Eigen::Vector2d& min_xy, const Eigen::Vector2d& max_xy,
                   const SlabCullOptions& options)
    : min_x_(min_xy.x()), min_y_(min_xy.y()), column_m_(options.column_m) {
  if (storeys.size() < 2) return;
  const double max_x = max_xy.x(), max_y = max_xy.y();
  constexpr double kMaxColumns = 16e6;  // a footprint of 2 km × 2 km at 0.5 m
  const double columns = (std::floor((max_x - min_x_) / column_m_) + 1) *
                         (std::floor((max_y - min_y_) / column_m_) + 1);
  if (!std::isfinite(columns) || columns > kMaxColumns) return;
  nx_ = static_cast<int>(std::floor((max_x - min_x_) / column_m_)) + 1;
  ny_ = static_cast<int>(std::floor((max_y - min_y_) / column_m_)) + 1;
  const int per_side = std::max(1, static_cast<int>(std::lround(column_m_ / options.probe_m)));
  for (size_t s = 1; s < storeys.size(); ++s) {
    const double z_s = storeys[s].height_m;
    Boundary b;
    b.z_lo = static_cast<float>(z_s - options.band_below_m);
    b.z_hi = static_cast<float>(z_s + options.band_above_m);
    // A band that reaches into the storey below's sensor heights would hide nothing useful and
    // could hide what is seen over a low parapet: storeys closer than the band are skipped.
    if (b.z_lo <= storeys[s - 1].height_m + 1.0) continue;
    b.closed.assign(static_cast<size_t>(nx_) * ny_, 0);
    ParallelFor(0, ny_, [&](int cy) {
      for (int cx = 0; cx < nx_; ++cx) {
        bool closed = true;
        for (int py = 0; py < per_side && closed; ++py) {
          for (int px = 0; px < per_side && closed; ++px) {
            const float x = static_cast<float>(min_x_ + (cx + (px + 0.5) / per_side) * column_m_);
            const float y = static_cast<float>(min_y_ + (cy + (py + 0.5) / per_side) * column_m_);
            closed = rays.Occluded({x, y, b.z_hi}, {x, y, b.z_lo}, 0.0f);
          }
        }
        b.closed[static_cast<size_t>(cy) * nx_ + cx] = closed ? 1 : 0;
      }
    });
    probe_rays_ += static_cast<uint64_t>(nx_) * ny_ * per_side * per_side;  // at most
    boundaries_.push_back(std::move(b));
  }
}

double SlabCull::ClosedShare(size_t b) const {
  const auto& c = boundaries_[b].closed;
  return c.empty() ? 0.0
                   : static_cast<double>(std::count(c.begin(), c.end(), 1)) /
                         static_cast<double>(c.size());
}

bool SlabCull::Closed(const Boundary& b, double x0, double x1, double y0, double y1) const {
  const double gx0 = std::floor((x0 - min_x_) / column_m_),
               gx1 = std::floor((x1 - min_x_) / column_m_);
  const double gy0 = std::floor((y0 - min_y_) / column_m_),
               gy1 = std::floor((y1 - min_y_) / column_m_);
  // Outside the footprint nothing is known to be closed.
  if (!(gx0 >= 0 && gy0 >= 0 && gx1 < nx_ && gy1 < ny_)) return false;
  for (int cy = static_cast<int>(gy0); cy <= static_cast<int>(gy1); ++cy) {
    const uint8_t* row = &b.closed[static_cast<size_t>(cy) * nx_];
    for (int cx = static_cast<int>(gx0); cx <= static_cast<int>(gx1); ++cx) {
      if (!row[cx]) return false;
    }
  }
  return true;
}

bool SlabCull::Hides(const Eigen::Vector3f& p, const Eigen::Vector3f& lo,
                     const Eigen::Vector3f& hi) const {
  for (const Boundary& b : boundaries_) {
    // The band between the sensor and the whole box: sensor below and box above, or the
    // reverse; d_near/d_far are the box's nearest and farthest heights from the sensor.
    // kMargin keeps the box clear of the band, so a face met in the band is never within the
    // exact test's end epsilon of a target.
    constexpr float kMargin = 0.05f;
    double d_near, d_far, band_near, band_far;
    if (p.z() < b.z_lo && lo.z() > b.z_hi + kMargin) {
      d_near = lo.z() - p.z();
      d_far = hi.z() - p.z();
      band_near = b.z_lo - p.z();
      band_far = b.z_hi - p.z();
    } else if (p.z() > b.z_hi && hi.z() < b.z_lo - kMargin) {
      d_near = p.z() - hi.z();
      d_far = p.z() - lo.z();
      band_near = p.z() - b.z_hi;
      band_far = p.z() - b.z_lo;
    } else {
      continue;
    }
    // A segment to a box point at height distance d is within the band for the share s of its
    // length in [band_near / d, band_far / d]; over the box, s lies in [s0, s1].
    const double s0 = band_near / d_far, s1 = band_far / d_near;
    // Its xy there: p + s (q - p) for q in the box, extreme at the corners and at s0 or s1.
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (double s : {s0, s1}) {
      for (double qx : {lo.x(), hi.x()}) {
        const double x = p.x() + s * (qx - p.x());
        x0 = std::min(x0, x);
        x1 = std::max(x1, x);
      }
      for (double qy : {lo.y(), hi.y()}) {
        const double y = p.y() + s * (qy - p.y());
        y0 = std::min(y0, y);
        y1 = std::max(y1, y);
      }
    }
    if (Closed(b, x0, x1, y0, y1)) return true;
  }
  return false;
}

}  // namespace covplan
