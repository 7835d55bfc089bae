#include "core/model/occupancy_builder.h"

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

// A 4 x 3 x 2.5 m room: floor, four walls (0.2 m thick boxes), no ceiling.
TriangleMesh BoxRoom() {
  TriangleMesh room = testing_util::MakeBox({0, 0, -0.2f}, {4, 3, 0}, "floor");
  room.Append(testing_util::MakeBox({0, 0, 0}, {4, 0.2f, 2.5f}, "wall_s"));
  room.Append(testing_util::MakeBox({0, 2.8f, 0}, {4, 3, 2.5f}, "wall_n"));
  room.Append(testing_util::MakeBox({0, 0, 0}, {0.2f, 3, 2.5f}, "wall_w"));
  room.Append(testing_util::MakeBox({3.8f, 0, 0}, {4, 3, 2.5f}, "wall_e"));
  return room;
}

bool Occupied(const octomap::OcTree& tree, double x, double y, double z) {
  const octomap::OcTreeNode* n = tree.search(x, y, z);
  return n != nullptr && tree.isNodeOccupied(n);
}

TEST(OccupancyBuilder, WallsOccupiedInsideFree) {
  Context ctx;
  size_t voxels = 0;
  const auto tree = BuildOccupancy(BoxRoom(), 0.075, ctx, &voxels);
  EXPECT_GT(voxels, 1000u);
  // Wall surfaces are occupied (both faces of the south wall, the floor top), in the voxel
  // behind the surface where it lies on a voxel face (the floor top at z = 0).
  EXPECT_TRUE(Occupied(*tree, 2.0, 0.19, 1.0));
  EXPECT_TRUE(Occupied(*tree, 2.0, 0.01, 1.0));
  EXPECT_TRUE(Occupied(*tree, 2.0, 1.5, -0.01));
  EXPECT_FALSE(Occupied(*tree, 2.0, 1.5, 0.01));
  EXPECT_TRUE(Occupied(*tree, 0.19, 1.5, 2.0));
  // The room's air is not.
  for (double x = 0.5; x < 3.5; x += 0.3) {
    for (double z = 0.2; z < 2.4; z += 0.3) EXPECT_FALSE(Occupied(*tree, x, 1.5, z));
  }
  EXPECT_FALSE(Occupied(*tree, 2.0, 1.5, 3.0));  // above the walls
}

}  // namespace
}  // namespace covplan
