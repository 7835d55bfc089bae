// Target set: area-uniform seeded samples, the voxel filter, and target selection.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <tuple>
#include <utility>

#include "core/model/building_generator.h"
#include "core/model/storey_detector.h"
#include "core/model/target_sampler.h"
#include "core/model/target_selection.h"
#include "core/model/voxel_filter.h"
#include "tests/support/pcl_uniform_sampling.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

using testing_util::MakeBox;

TEST(TargetSampler, SeededAndProportionalToArea) {
  const TriangleMesh box = MakeBox({0, 0, 0}, {2, 1, 1});  // area 10 m²
  const SurfaceSamples sa = SampleSurface(box, 1000, 7), sb = SampleSurface(box, 1000, 7),
                       sc = SampleSurface(box, 1000, 8);
  EXPECT_EQ(sa.positions, sb.positions);
  EXPECT_NE(sa.positions.front(), sc.positions.front());
  std::vector<uint32_t> all(sa.positions.size());
  for (uint32_t i = 0; i < all.size(); ++i) all[i] = i;
  const auto a = MakeTargets(box, sa, all);
  EXPECT_NEAR(static_cast<double>(a.size()), 10000.0, 300.0);
  // Uniform by area: the two 2 x 1 faces (z = 0, z = 1) hold 40 % of the points.
  size_t on_big = 0;
  for (const auto& p : a) on_big += (p.position.z() < 1e-5f || p.position.z() > 1 - 1e-5f);
  EXPECT_NEAR(on_big / static_cast<double>(a.size()), 0.4, 0.03);
  // Every point lies on its triangle's plane, with that triangle's unit normal.
  for (const auto& p : a) {
    const Eigen::Vector3f n = box.area_normal(p.triangle).normalized();
    EXPECT_NEAR(n.dot(p.position - box.corner(p.triangle, 0)), 0.0f, 1e-5f);
    EXPECT_TRUE(p.normal.isApprox(n));
  }
}

TEST(VoxelFilter, OnePointPerVoxelAndEachIsASurfacePoint) {
  const TriangleMesh box = MakeBox({0, 0, 0}, {2, 1, 1});
  const SurfaceSamples samples = SampleSurface(box, 4000, 1);
  const double leaf = 0.1;
  const auto kept_indices = VoxelFilter(samples.positions, leaf);
  ASSERT_TRUE(std::is_sorted(kept_indices.begin(), kept_indices.end()));
  const auto kept = MakeTargets(box, samples, kept_indices);
  std::set<std::tuple<int, int, int>> voxels, all_voxels;
  auto key = [&](const Eigen::Vector3f& p) {
    return std::make_tuple(static_cast<int>(std::floor(p.x() / leaf)),
                           static_cast<int>(std::floor(p.y() / leaf)),
                           static_cast<int>(std::floor(p.z() / leaf)));
  };
  for (const auto& p : samples.positions) all_voxels.insert(key(p));
  for (const auto& p : kept) {
    EXPECT_TRUE(voxels.insert(key(p.position)).second) << "two points in one voxel";
    // A real sample: on the box surface (some coordinate at a face), not a centroid.
    const bool on_face = std::abs(p.position.x()) < 1e-5f || std::abs(p.position.x() - 2) < 1e-5f ||
                         std::abs(p.position.y()) < 1e-5f || std::abs(p.position.y() - 1) < 1e-5f ||
                         std::abs(p.position.z()) < 1e-5f || std::abs(p.position.z() - 1) < 1e-5f;
    EXPECT_TRUE(on_face);
  }
  EXPECT_EQ(voxels.size(), all_voxels.size());                    // no occupied voxel is lost
  EXPECT_EQ(VoxelFilter(samples.positions, leaf), kept_indices);  // deterministic
}

// The streaming filter keeps exactly the samples PCL's UniformSampling keeps: on a box, and on
// the generated building's walls, floors and slabs (1.6 M samples), at the paper's leaf and a
// coarse one. Its targets carry their triangles.
TEST(VoxelFilter, KeepsWhatPclKeeps) {
  const TriangleMesh building = GenerateArtificialBuilding();
  for (const auto& [mesh, density] :
       {std::pair{MakeBox({0, 0, 0}, {2, 1, 1}), 4000.0}, std::pair{building, 1000.0}}) {
    const SurfaceSamples samples = SampleSurface(mesh, density, 5);
    for (double leaf : {0.1, 0.37}) {
      const std::vector<uint32_t> pcl = testing_util::PclUniformSampling(samples.positions, leaf);
      EXPECT_EQ(VoxelFilter(samples.positions, leaf), pcl) << "leaf " << leaf;
      VoxelFilterStream stream(leaf);
      ForEachSurfaceSample(mesh, density, 5,
                           [&](const Eigen::Vector3f& p, uint32_t t) { stream.Add(p, t); });
      EXPECT_EQ(stream.added(), samples.positions.size());
      EXPECT_EQ(stream.voxel_count(), pcl.size());
      const std::vector<VoxelFilterStream::Kept> kept = stream.Finish();
      ASSERT_EQ(kept.size(), pcl.size());
      for (size_t i = 0; i < kept.size(); ++i) {
        ASSERT_EQ(kept[i].sample, pcl[i]);
        EXPECT_EQ(kept[i].position, samples.positions[pcl[i]]);
        EXPECT_EQ(kept[i].triangle, samples.triangles[pcl[i]]);
      }
      EXPECT_EQ(stream.voxel_count(), 0u) << "Finish empties the stream";
    }
  }
}

// A point with a NaN or infinite coordinate is dropped, and the others keep their numbers.
TEST(VoxelFilter, DropsNonFinitePoints) {
  const float inf = std::numeric_limits<float>::infinity();
  const std::vector<Eigen::Vector3f> points = {
      {0.05f, 0.05f, 0.05f}, {std::nanf(""), 0, 0}, {inf, 0, 0}, {1.05f, 0.05f, 0.05f}};
  EXPECT_EQ(VoxelFilter(points, 0.1), (std::vector<uint32_t>{0, 3}));
}

TEST(TargetSelection, ByElementStoreyAndBox) {
  const TriangleMesh m = GenerateArtificialBuilding();
  const auto levels = DetectStoreys(m, StoreyOptions());
  TargetCriteria walls;
  walls.element_patterns = {"wall_.*"};
  auto w = SelectTargetMesh(m, levels, walls);
  ASSERT_TRUE(w.ok());
  for (size_t t = 0; t < w->triangle_count(); ++t) {
    EXPECT_EQ(w->element_names[w->triangle_element[t]].rfind("wall_", 0), 0u);
  }
  TargetCriteria ramp_box;
  ramp_box.element_patterns = {"ramp", "platform"};
  ramp_box.boxes = {Eigen::AlignedBox3d(Eigen::Vector3d(8, 0, -1), Eigen::Vector3d(12.5, 3, 1))};
  auto r = SelectTargetMesh(m, levels, ramp_box);
  ASSERT_TRUE(r.ok());
  EXPECT_GT(r->triangle_count(), 0u);
  EXPECT_LT(r->triangle_count(), w->triangle_count());
  TargetCriteria storey0;
  storey0.storeys = {0};
  EXPECT_EQ(SelectTargetMesh(m, levels, storey0)->triangle_count(), m.triangle_count());
}

TEST(TargetSelection, BadInputIsExplained) {
  const TriangleMesh m = GenerateArtificialBuilding();
  const auto levels = DetectStoreys(m, StoreyOptions());
  TargetCriteria bad_regex;
  bad_regex.element_patterns = {"wall_(["};
  EXPECT_EQ(SelectTargetMesh(m, levels, bad_regex).status().code(),
            absl::StatusCode::kInvalidArgument);
  TargetCriteria nothing;
  nothing.element_patterns = {"no_such_element"};
  const auto s = SelectTargetMesh(m, levels, nothing).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("matches no triangle"), std::string::npos);
  TargetCriteria storey9;
  storey9.storeys = {9};
  EXPECT_NE(SelectTargetMesh(m, levels, storey9).status().message().find("does not exist"),
            std::string::npos);
}

}  // namespace
}  // namespace covplan
