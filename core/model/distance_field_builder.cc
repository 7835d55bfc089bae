#include "core/model/distance_field_builder.h"

#include <algorithm>
#include <cmath>

#include "core/model/internal/flood_fill.h"
#include "core/util/parallel_for.h"
#include "core/util/stages.h"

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

  // 1. Unsigned distance in the band. The grid is cut into slabs of kSlabBlocks block columns
  // along x, built in parallel into separate fields and merged: each voxel's value is a
  // minimum, so the result does not depend on the thread count.
  constexpr int B = DistanceField::kBlock;
  constexpr int kSlabBlocks = 4;
  const int blocks_x = (dims.x() + B - 1) / B;
  const int slabs = (blocks_x + kSlabBlocks - 1) / kSlabBlocks;
  std::vector<DistanceField> parts(slabs, DistanceField(origin, h, dims, trunc));
  const size_t n = mesh.triangles.size();
  ParallelFor(0, slabs, [&](int s) {
    DistanceField& part = parts[s];
    const int slab_x0 = s * kSlabBlocks * B;
    const int slab_x1 = std::min(dims.x(), (s + 1) * kSlabBlocks * B) - 1;
    for (size_t t = 0; t < n; ++t) {
      const Vector3d a = mesh.corner(t, 0).cast<double>(), b = mesh.corner(t, 1).cast<double>(),
                     c = mesh.corner(t, 2).cast<double>();
      const Vector3d lo = a.cwiseMin(b).cwiseMin(c) - Vector3d::Constant(trunc);
      const Vector3d hi = a.cwiseMax(b).cwiseMax(c) + Vector3d::Constant(trunc);
      Eigen::Vector3i i0 = ((lo - origin) / h).array().floor().cast<int>().max(0);
      Eigen::Vector3i i1 = ((hi - origin) / h).array().floor().cast<int>().min(dims.array() - 1);
      i0.x() = std::max(i0.x(), slab_x0);
      i1.x() = std::min(i1.x(), slab_x1);
      if (i0.x() > i1.x()) continue;
      for (int bk = i0.z() / B; bk <= i1.z() / B; ++bk) {
        for (int bj = i0.y() / B; bj <= i1.y() / B; ++bj) {
          for (int bi = i0.x() / B; bi <= i1.x() / B; ++bi) {
            int16_t* block = nullptr;  // allocated on the first voxel within the band
            for (int k = std::max(i0.z(), bk * B); k <= std::min(i1.z(), bk * B + B - 1); ++k) {
              for (int j = std::max(i0.y(), bj * B); j <= std::min(i1.y(), bj * B + B - 1); ++j) {
                for (int i = std::max(i0.x(), bi * B); i <= std::min(i1.x(), bi * B + B - 1); ++i) {
                  const Vector3d p = origin + (Vector3d(i, j, k) + Vector3d::Constant(0.5)) * h;
                  const double d = (p - ClosestPointOnTriangle(p, a, b, c)).norm();
                  if (d > trunc) continue;
                  if (block == nullptr) block = part.MutableBlock(bi, bj, bk);
                  int16_t& v = block[((k - bk * B) * B + (j - bj * B)) * B + (i - bi * B)];
                  const int16_t q = part.Quantise(d);
                  if (v == DistanceField::kUnknown || q < v) v = q;
                }
              }
            }
          }
        }
      }
    }
    part.ShrinkToFit();  // the parts are all held until merged
  });
  size_t blocks = 0;
  for (const auto& part : parts) blocks += part.block_count();
  field.ReserveBlocks(blocks);
  for (auto& part : parts) field.AdoptBlocks(std::move(part));
  field.SortBlocks();
  ctx.Progress(stages::kDistanceField, 0.8);

  // 2. Flood fill of free space over the whole grid (one bit per voxel).
  internal::VoxelBits blocked(dims);
  const double surface = h * std::sqrt(3.0) / 2.0;
  field.ForEachKnown([&](int i, int j, int k, float d) {
    if (d < surface) blocked.Set(i, j, k);
  });
  std::vector<Eigen::Vector3i> seed_voxels;
  for (int k = 0; k < dims.z(); ++k) {  // the grid's x = 0 face reaches its whole border
    for (int j = 0; j < dims.y(); ++j) seed_voxels.emplace_back(0, j, k);
  }
  for (const auto& s : free_seeds) {
    seed_voxels.push_back(((s.cast<double>() - origin) / h).array().floor().cast<int>());
  }
  ctx.Progress(stages::kDistanceField, 0.85);
  const internal::VoxelBits outside = internal::FloodFill(blocked, seed_voxels);
  ctx.Progress(stages::kDistanceField, 0.95);

  // 3. Signs: negative where not reached from outside, except for the blocked voxels on the
  // boundary of the outside (the surface itself, seen from the free side). The test reads the
  // bit sets only, so the field is changed as it is visited.
  auto out = [&](int i, int j, int k) { return field.InGrid(i, j, k) && outside.Get(i, j, k); };
  field.NegateWhere([&](int i, int j, int k) {
    if (outside.Get(i, j, k)) return false;
    return !(blocked.Get(i, j, k) && (out(i - 1, j, k) || out(i + 1, j, k) || out(i, j - 1, k) ||
                                      out(i, j + 1, k) || out(i, j, k - 1) || out(i, j, k + 1)));
  });
  return field;
}

}  // namespace covplan
