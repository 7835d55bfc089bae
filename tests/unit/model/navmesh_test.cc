#include "core/model/navmesh.h"

#include <gtest/gtest.h>

#include "core/model/building_generator.h"
#include "core/model/navmesh_builder.h"
#include "core/model/storey_detector.h"

namespace covplan {
namespace {

using Info = ArtificialBuildingInfo;

Eigen::Vector3f P(const double (&p)[3]) {
  return Eigen::Vector3f(static_cast<float>(p[0]), static_cast<float>(p[1]),
                         static_cast<float>(p[2]));
}

std::unique_ptr<NavMesh> Build(const TriangleMesh& mesh, double radius_m, double max_step_m = 0.2) {
  NavMeshOptions o;
  o.agent = {radius_m, 1.0, max_step_m, 30.0};
  Context ctx;
  auto nav = BuildNavMesh(mesh, o, ctx);
  EXPECT_TRUE(nav.ok()) << nav.status();
  return nav.ok() ? std::move(*nav) : nullptr;
}

uint64_t SnapRef(const NavMesh& nav, const Eigen::Vector3f& p) {
  auto s = nav.Snap(p, 0.5);
  EXPECT_TRUE(s.ok()) << s.status();
  return s.ok() ? s->polygon : 0;
}

TEST(NavMesh, ArtificialBuildingReachability) {
  const auto nav = Build(GenerateArtificialBuilding(), 0.25);  // a 0.5 m wide robot
  ASSERT_NE(nav, nullptr);
  const uint64_t hall = SnapRef(*nav, P(Info::kHallPoint));
  const auto reach = nav->ReachableFrom(hall);
  auto reachable = [&](const double(&p)[3]) {
    return std::binary_search(reach.begin(), reach.end(), SnapRef(*nav, P(p)));
  };
  EXPECT_TRUE(reachable(Info::kWestRoomPoint)) << "through a 0.9 m door";
  EXPECT_TRUE(reachable(Info::kNorthWestRoomPoint));
  EXPECT_TRUE(reachable(Info::kPlatformPoint)) << "up the ramp";
  // The doorless room has floor (it snaps) but no way in.
  EXPECT_FALSE(reachable(Info::kClosedRoomPoint));
}

TEST(NavMesh, DoorsTooNarrowForAWideRobot) {
  const auto nav = Build(GenerateArtificialBuilding(), 0.6);  // 1.2 m wide
  ASSERT_NE(nav, nullptr);
  EXPECT_FALSE(
      nav->Connected(SnapRef(*nav, P(Info::kHallPoint)), SnapRef(*nav, P(Info::kWestRoomPoint))));
}

TEST(NavMesh, SnapFarFromFloorNamesTheDistance) {
  const auto nav = Build(GenerateArtificialBuilding(), 0.25);
  ASSERT_NE(nav, nullptr);
  const auto s = nav->Snap({8.0f, 4.0f, 2.4f}, 0.5);
  EXPECT_EQ(s.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(s.status().message().find("2.4 m from any traversable floor"), std::string::npos)
      << s.status();
}

// A point under a sloped ramp lies within the ramp polygon's bounds but far below its surface:
// the tolerance holds vertically too, so it is not on the ramp.
TEST(NavMesh, SnapUnderARampIsNotOnIt) {
  TriangleMesh ramp;  // 6 x 3 m, rising 2 m to the east (18 degrees), nothing under it
  ramp.vertices = {{0, 0, 0}, {6, 0, 2}, {6, 3, 2}, {0, 3, 0}};
  ramp.triangles = {{0, 1, 2}, {0, 2, 3}};
  ramp.triangle_element = {0, 0};
  ramp.element_names = {"ramp"};
  const auto nav = Build(ramp, 0.25);
  ASSERT_NE(nav, nullptr);
  const auto on = nav->Snap({3.0f, 1.5f, 1.0f}, 0.3);
  ASSERT_TRUE(on.ok()) << on.status();
  EXPECT_NEAR(on->position.z(), 1.0f, 0.06f);
  const auto under = nav->Snap({4.5f, 1.5f, 0.0f}, 0.3);
  EXPECT_EQ(under.status().code(), absl::StatusCode::kNotFound) << "on the ramp 1.5 m above";
  EXPECT_NE(under.status().message().find("1.5 m from any traversable floor"), std::string::npos)
      << under.status();
}

TEST(NavMesh, StairsClimbableOnlyWithALargeEnoughStep) {
  StoreyBuildingOptions o;
  o.storeys = 3;
  const TriangleMesh mesh = GenerateStoreyBuilding(o);
  ASSERT_LT(StairRiserM(o), 0.18);
  const Eigen::Vector3f ground(o.width_m / 2 + 1, o.depth_m / 2, 0.0f);
  for (int k = 1; k < 3; ++k) {
    const Eigen::Vector3f upper(o.width_m / 2 + 1, o.depth_m / 2, k * o.storey_height_m);
    const auto climbs = Build(mesh, 0.25, 0.2);
    ASSERT_NE(climbs, nullptr);
    EXPECT_TRUE(climbs->Connected(SnapRef(*climbs, ground), SnapRef(*climbs, upper)))
        << "storey " << k;
    const auto cannot = Build(mesh, 0.25, 0.15);
    ASSERT_NE(cannot, nullptr);
    EXPECT_FALSE(cannot->Connected(SnapRef(*cannot, ground), SnapRef(*cannot, upper)))
        << "storey " << k;
  }
}

TEST(NavMesh, SerializeRoundTrip) {
  const auto nav = Build(GenerateArtificialBuilding(), 0.25);
  ASSERT_NE(nav, nullptr);
  auto back = NavMesh::Deserialize(nav->Serialize());
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ((*back)->Serialize(), nav->Serialize());
  EXPECT_EQ((*back)->polygon_count(), nav->polygon_count());
  EXPECT_EQ(NavMesh::Deserialize("nope").status().code(), absl::StatusCode::kDataLoss);
}

TEST(NavMesh, BadProfileIsRejected) {
  NavMeshOptions o;
  o.agent.max_slope_deg = 95;
  Context ctx;
  EXPECT_EQ(BuildNavMesh(GenerateArtificialBuilding(), o, ctx).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace covplan
