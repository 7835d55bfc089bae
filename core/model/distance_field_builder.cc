#include "core/model/distance_field_builder.h"

#include <cmath>
#include <deque>

namespace covplan {
namespace {

using Eigen::Vector3d;

// Closest point on triangle abc to p (Ericson, RTCD §5.1.5, by Voronoi regions).
Vector3d ClosestPointOnTriangle(const Vector3d& p, const Vector3d& a, const Vector3d& b,
                                const Vector3d& c) {
  const Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  }
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

}  // namespace

DistanceField BuildDistanceField(const TriangleMesh& mesh, const DistanceFieldOptions& options,
                                 const std::vector<Eigen::Vector3f>& free_seeds, Context& ctx) {
  const double h = options.voxel_m, trunc = options.truncation_m;
  Eigen::Vector3f lo_f, hi_f;
  mesh.Bounds(lo_f, hi_f);
  const double pad = trunc + 2 * h;
  const Vector3d origin = lo_f.cast<double>() - Vector3d::Constant(pad);
  const Vector3d size = (hi_f - lo_f).cast<double>() + Vector3d::Constant(2 * pad);
  const Eigen::Vector3i dims = (size / h).array().ceil().cast<int>();
  DistanceField field(origin, h, dims, trunc);

  // 1. Unsigned distance in the band.
  const size_t n = mesh.triangles.size();
  for (size_t t = 0; t < n; ++t) {
    const Vector3d a = mesh.corner(t, 0).cast<double>(), b = mesh.corner(t, 1).cast<double>(),
                   c = mesh.corner(t, 2).cast<double>();
    const Vector3d lo = a.cwiseMin(b).cwiseMin(c) - Vector3d::Constant(trunc);
    const Vector3d hi = a.cwiseMax(b).cwiseMax(c) + Vector3d::Constant(trunc);
    const Eigen::Vector3i i0 = ((lo - origin) / h).array().floor().cast<int>().max(0);
    const Eigen::Vector3i i1 = ((hi - origin) / h).array().floor().cast<int>().min(dims.array() - 1);
    for (int k = i0.z(); k <= i1.z(); ++k) {
      for (int j = i0.y(); j <= i1.y(); ++j) {
        for (int i = i0.x(); i <= i1.x(); ++i) {
          const Vector3d p = origin + (Vector3d(i, j, k) + Vector3d::Constant(0.5)) * h;
          const double d = (p - ClosestPointOnTriangle(p, a, b, c)).norm();
          if (d > trunc) continue;
          float old;
          if (!field.Get(i, j, k, &old) || d < old) field.Set(i, j, k, static_cast<float>(d));
        }
      }
    }
    if ((t & 1023) == 0) ctx.Progress("distance_field", 0.8 * t / n);
  }

  // 2. Flood fill of free space over the whole grid (bitsets: 1 bit per voxel).
  const uint64_t nx = dims.x(), ny = dims.y(), nz = dims.z(), total = nx * ny * nz;
  auto index = [&](uint64_t i, uint64_t j, uint64_t k) { return i + nx * (j + ny * k); };
  std::vector<bool> blocked(total, false), outside(total, false);
  const double surface = h * std::sqrt(3.0) / 2.0;
  field.ForEachKnown([&](int i, int j, int k, float d) {
    if (d < surface) blocked[index(i, j, k)] = true;
  });
  std::deque<uint64_t> queue;
  auto seed = [&](uint64_t v) {
    if (!blocked[v] && !outside[v]) {
      outside[v] = true;
      queue.push_back(v);
    }
  };
  for (uint64_t k = 0; k < nz; ++k) {
    for (uint64_t j = 0; j < ny; ++j) {
      for (uint64_t i = 0; i < nx; ++i) {
        if (i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1) {
          seed(index(i, j, k));
        }
      }
    }
  }
  for (const auto& s : free_seeds) {
    const Eigen::Vector3i v = ((s.cast<double>() - origin) / h).array().floor().cast<int>();
    if (field.InGrid(v.x(), v.y(), v.z())) seed(index(v.x(), v.y(), v.z()));
  }
  ctx.Progress("distance_field", 0.85);
  while (!queue.empty()) {
    const uint64_t v = queue.front();
    queue.pop_front();
    const uint64_t i = v % nx, j = (v / nx) % ny, k = v / (nx * ny);
    if (i > 0) seed(v - 1);
    if (i + 1 < nx) seed(v + 1);
    if (j > 0) seed(v - nx);
    if (j + 1 < ny) seed(v + nx);
    if (k > 0) seed(v - nx * ny);
    if (k + 1 < nz) seed(v + nx * ny);
  }
  ctx.Progress("distance_field", 0.95);

  // 3. Signs.
  struct Signed {
    int i, j, k;
    float d;
  };
  std::vector<Signed> negatives;
  field.ForEachKnown([&](int i, int j, int k, float d) {
    const uint64_t v = index(i, j, k);
    if (outside[v]) return;
    if (blocked[v]) {
      const bool touches = (i > 0 && outside[v - 1]) || (i + 1 < dims.x() && outside[v + 1]) ||
                           (j > 0 && outside[v - nx]) || (j + 1 < dims.y() && outside[v + nx]) ||
                           (k > 0 && outside[v - nx * ny]) ||
                           (k + 1 < dims.z() && outside[v + nx * ny]);
      if (touches) return;
    }
    negatives.push_back({i, j, k, -d});
  });
  for (const auto& s : negatives) field.Set(s.i, s.j, s.k, s.d);
  return field;
}

}  // namespace covplan
