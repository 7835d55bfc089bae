// Whole plans on the real buildings in ../shared/models (IFC2X3, IFC4) and on the generated
// sample in other frames: what a site engineer gets from `covplan plan MODEL` with no --start.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

#include "core/model/bim_semantics.h"
#include "core/model/profile_loader.h"
#include "core/plan/coverage_report.h"
#include "core/plan/plan_builder.h"
#include "core/plan/plan_export.h"
#include "core/plan/plan_options.h"
#include "core/util/file_io.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

absl::StatusOr<ModelBundle> Convert(const std::string& path, v1::ConversionParams params,
                                    const std::string& robot = "spot") {
  if (!params.has_robot()) {
    auto r = LoadRobotProfile(robot);
    if (!r.ok()) return r.status();
    *params.mutable_robot() = *r;
  }
  Context ctx;
  return ConvertModel(path, params, ctx);
}

// As `covplan plan --selector greedy` does: PlanOptions with its defaults (the coverage target
// among them) but the paper's selector, which these tests' stop counts were set for (the mip
// default is measured in bench/selection_bench.cc).
absl::StatusOr<PlanResult> Plan(const ModelBundle& b, std::optional<Eigen::Vector3f> start = {}) {
  v1::PlanOptions options;
  options.set_selector("greedy");
  if (start) {
    options.mutable_start()->set_x(start->x());
    options.mutable_start()->set_y(start->y());
    options.mutable_start()->set_z(start->z());
  }
  options.set_seed(1);
  auto r = ToPlanRequest(options, b);
  if (!r.ok()) return r.status();
  Context ctx;
  return BuildPlan(b, *r, ctx);
}

// The generated sample shifted, rotated or scaled: (x, y, z) -> f(x, y, z), written as OBJ.
std::string TransformedSample(const std::string& name,
                              const std::function<Eigen::Vector3d(Eigen::Vector3d)>& f) {
  std::ifstream in(testing_util::DataPath("artificial_building.obj"));
  std::ostringstream out;
  out.precision(12);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("v ", 0) == 0) {
      std::istringstream v(line.substr(2));
      Eigen::Vector3d p;
      v >> p.x() >> p.y() >> p.z();
      p = f(p);
      out << "v " << p.x() << " " << p.y() << " " << p.z() << "\n";
    } else {
      out << line << "\n";
    }
  }
  return testing_util::WriteInFreshDir("frame_" + name, name + ".obj", out.str());
}

TEST(SamplePlan, HeadlineIsTheCoverageOfWhatTheRobotCanSee) {
  auto r = Plan(testing_util::ArtificialBundle(), Eigen::Vector3f(1.5f, 1.5f, 0));
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Plan& p = r->plan;
  const v1::CoverageReport& c = p.coverage();
  // Exterior faces and the doorless room's inside make the plain ratio look bad...
  EXPECT_LT(p.metrics().coverage_ratio(), 0.6);
  // ...while nearly everything the robot can see is covered.
  EXPECT_GE(p.metrics().observable_coverage_ratio(), 0.99);
  EXPECT_EQ(p.metrics().observable_target_count(), c.observable_target_count());
  EXPECT_EQ(c.covered().target_count() + c.below_min_reward().target_count() +
                c.in_unreachable_parts().target_count() + c.not_observable().target_count(),
            c.target_count());
  EXPECT_GT(c.not_observable().area_m2(), 100.0);
  EXPECT_NEAR(c.covered().area_m2() + c.below_min_reward().area_m2() +
                  c.in_unreachable_parts().area_m2() + c.not_observable().area_m2(),
              c.target_area_m2(), 1e-6 * c.target_area_m2());
  ASSERT_EQ(c.storeys_size(), 1);
  EXPECT_GT(c.storeys(0).reachable_area_m2(), 100.0);
  // The doorless room (x 12.1..15.8, y 8.6..11.3) is a part the robot cannot reach, with the
  // inside of its walls seen only from there.
  bool doorless = false;
  for (const auto& u : c.unreachable_parts()) {
    if (u.location().x() > 12.1 && u.location().y() > 8.6 && u.targets().area_m2() > 20) {
      doorless = true;
      EXPECT_NE(u.reason().find("closed door"), std::string::npos) << u.reason();
    }
  }
  EXPECT_TRUE(doorless);
  EXPECT_EQ(p.frame_id(), "model");
  EXPECT_EQ(p.length_unit(), "m");
  // Per element, by the mesh's element names (OBJ groups here).
  std::set<std::string> names;
  for (const auto& e : c.elements()) {
    names.insert(e.element());
    EXPECT_NEAR(e.covered_fraction(), static_cast<double>(e.covered_count()) / e.target_count(),
                1e-12);
  }
  EXPECT_TRUE(names.count("ramp"));
}

TEST(FramePlan, FarFromTheOriginPlansInTheModelFrame) {
  const Eigen::Vector3d shift(20000, 30000, 112);
  const std::string path =
      TransformedSample("shifted", [&](Eigen::Vector3d p) { return Eigen::Vector3d(p + shift); });
  auto b = Convert(path, {});
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_NE(OriginOffset(*b), Eigen::Vector3d::Zero());
  v1::PlanOptions options;  // the start as the user gives it: in the model frame
  options.mutable_start()->set_x(1.5 + shift.x());
  options.mutable_start()->set_y(1.5 + shift.y());
  options.mutable_start()->set_z(shift.z());
  options.set_selector("greedy");  // as Plan() below
  auto request = ToPlanRequest(options, *b);
  ASSERT_TRUE(request.ok()) << request.status();
  Context ctx;
  auto r = BuildPlan(*b, *request, ctx);
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Plan& p = r->plan;
  EXPECT_NEAR(p.start().x(), 1.5 + shift.x(), 0.3);
  EXPECT_NEAR(p.start().y(), 1.5 + shift.y(), 0.3);
  for (const auto& v : p.viewpoints()) {
    EXPECT_GT(v.base_position().x(), shift.x() - 0.1);
    EXPECT_LT(v.base_position().x(), shift.x() + 16.1);
    EXPECT_GT(v.base_position().y(), shift.y() - 0.1);
  }
  // The same plan as on the unshifted sample (the same shapes, the same seed).
  auto plain = Plan(testing_util::ArtificialBundle(), Eigen::Vector3f(1.5f, 1.5f, 0));
  ASSERT_TRUE(plain.ok());
  EXPECT_NEAR(p.metrics().observable_coverage_ratio(),
              plain->plan.metrics().observable_coverage_ratio(), 0.01);
}

TEST(FramePlan, MapCoordinatesTooCoarseForTheFileAreRefusedClearly) {
  const std::string path = TransformedSample("map", [](Eigen::Vector3d p) {
    return Eigen::Vector3d(p + Eigen::Vector3d(500000, 5400000, 112));
  });
  auto b = Convert(path, {});
  ASSERT_EQ(b.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(b.status().message().find("local coordinates"), std::string::npos) << b.status();
}

TEST(FramePlan, CentimetresAreRefusedWithTheScaleThatFixesThem) {
  const std::string path =
      TransformedSample("centimetres", [](Eigen::Vector3d p) { return Eigen::Vector3d(100 * p); });
  auto b = Convert(path, {});
  ASSERT_EQ(b.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(b.status().message().find("--scale 0.01"), std::string::npos) << b.status();
  v1::ConversionParams params;
  params.mutable_transform()->set_scale(0.01);  // the fix: the sample again
  auto fixed = Convert(path, params);
  ASSERT_TRUE(fixed.ok()) << fixed.status();
  EXPECT_NEAR(fixed->manifest.stats().walkable_area_m2(),
              testing_util::ArtificialBundle().manifest.stats().walkable_area_m2(), 10.0);
}

TEST(FramePlan, YUpReadAsZUpIsWarnedAndTheOptionFixesIt) {
  const std::string path = TransformedSample(
      "yup", [](Eigen::Vector3d p) { return Eigen::Vector3d(p.x(), p.z(), -p.y()); });
  auto b = Convert(path, {});
  ASSERT_TRUE(b.ok()) << b.status();
  bool warned = false;
  for (const auto& w : b->manifest.warnings()) warned |= w.find("--up-axis y") != std::string::npos;
  EXPECT_TRUE(warned);
  v1::ConversionParams params;
  params.mutable_transform()->set_up_axis(v1::UP_AXIS_Y);
  auto fixed = Convert(path, params);
  ASSERT_TRUE(fixed.ok()) << fixed.status();
  EXPECT_EQ(fixed->storeys.size(), 1u);
  for (const auto& w : fixed->manifest.warnings())
    EXPECT_EQ(w.find("--up-axis"), std::string::npos);
}

class DuplexPlan : public ::testing::Test {
 protected:
  static constexpr char kPath[] = "duplex_apartment/Duplex_A_20110907.ifc";
};

// The whole duplex, no --start: one apartment's ground floor, the rest reported with why.
TEST_F(DuplexPlan, WholeBuildingSaysWhatIsCutOffAndWhy) {
  COVPLAN_SHARED_MODEL_OR_SKIP(path, kPath);
  auto b = Convert(path, {});
  ASSERT_TRUE(b.ok()) << b.status();
  auto r = Plan(*b);
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::Plan& p = r->plan;
  EXPECT_EQ(p.frame_id(), "ifc_project");
  EXPECT_GT(p.viewpoints_size(), 5);
  EXPECT_GE(p.metrics().observable_coverage_ratio(), 0.99);
  const v1::CoverageReport& c = p.coverage();
  // Level 2 is cut off by the stair's risers (0.19 m against spot's 0.20 m step at a 0.02 m
  // navmesh cell); the other apartment's ground floor by its own front door, from outside.
  bool upper = false, other_flat = false;
  for (const auto& u : c.unreachable_parts()) {
    if (u.storey_name() == "Level 2" && u.limit() == "max_step_m") {
      upper = true;
      EXPECT_NE(u.reason().find("IfcStairFlight"), std::string::npos) << u.reason();
      // The profile the next test shows to climb it.
      EXPECT_NE(u.reason().find("max_step_m 0.22 m climbs it"), std::string::npos) << u.reason();
    }
    if (u.storey_name() == "Level 1" && u.walkable_area_m2() > 30) other_flat = true;
  }
  EXPECT_TRUE(upper);
  EXPECT_TRUE(other_flat);
  EXPECT_GT(c.in_unreachable_parts().area_m2(), 300.0);
  bool warned = false;
  for (const auto& w : p.warnings()) warned |= w.find("Level 2") != std::string::npos;
  EXPECT_TRUE(warned);
  // Per element, by GlobalId, with class and storey.
  std::set<std::string> classes;
  for (const auto& e : c.elements()) {
    EXPECT_EQ(e.global_id().size(), 22u);
    EXPECT_FALSE(e.storey().empty()) << e.global_id();
    classes.insert(e.ifc_class());
  }
  EXPECT_TRUE(classes.count("IfcWallStandardCase"));
  EXPECT_FALSE(classes.count("IfcFurnishingElement"));  // furniture is no target by default
  EXPECT_FALSE(classes.count("IfcDoor"));               // doors are open
  const std::string csv = ElementCoverageCsv(c);
  EXPECT_EQ(csv.rfind("element,global_id,ifc_class,", 0), 0u);
  EXPECT_EQ(static_cast<int>(std::count(csv.begin(), csv.end(), '\n')), c.elements_size() + 1);
}

// A profile whose step clears the risers covers both levels of the apartment.
TEST_F(DuplexPlan, AProfileThatClimbsTheStairCoversBothLevels) {
  COVPLAN_SHARED_MODEL_OR_SKIP(path, kPath);
  v1::ConversionParams params;
  *params.mutable_robot() = *LoadRobotProfile("spot");
  params.mutable_robot()->set_max_step_m(0.22);
  auto b = Convert(path, params);
  ASSERT_TRUE(b.ok()) << b.status();
  auto r = Plan(*b);
  ASSERT_TRUE(r.ok()) << r.status();
  std::set<int> storeys;
  for (const auto& v : r->plan.viewpoints()) storeys.insert(v.storey());
  EXPECT_EQ(storeys, (std::set<int>{0, 1}));
  for (const auto& s : r->plan.coverage().storeys()) EXPECT_GT(s.covered_count(), 1000u);
  EXPECT_GE(r->plan.metrics().observable_coverage_ratio(), 0.99);
}

// IFC4: the robot starts outside on the site's terrain and must pass the door to get in.
TEST(HousePlan, TheRobotPassesTheIfc4DoorToReachTheRoom) {
  COVPLAN_SHARED_MODEL_OR_SKIP(path, "ifcopenhouse_ifc4/IfcOpenHouse_IFC4.ifc");
  auto inside = [](const v1::Plan& p) {
    int n = 0;
    for (const auto& v : p.viewpoints()) {
      const auto& b = v.base_position();
      n += b.x() > -4.6 && b.x() < 4.8 && b.y() > 0.2 && b.y() < 4.8;  // inside the walls
    }
    return n;
  };
  const Eigen::Vector3f outside(7.0f, 0.0f, 0.0f);
  v1::ConversionParams open;
  open.set_site_terrain(true);
  auto b = Convert(path, open);
  ASSERT_TRUE(b.ok()) << b.status();
  auto r = Plan(*b, outside);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_GT(inside(r->plan), 0);
  v1::ConversionParams closed = open;
  closed.set_doors(v1::DOORS_CLOSED);
  auto bc = Convert(path, closed);
  ASSERT_TRUE(bc.ok()) << bc.status();
  auto rc = Plan(*bc, outside);
  ASSERT_TRUE(rc.ok()) << rc.status();
  EXPECT_EQ(inside(rc->plan), 0);
  EXPECT_LT(rc->plan.metrics().covered_target_count(), r->plan.metrics().covered_target_count());
}

// The default selector on a real house (issue 20's measure): at the 99 % coverage target, at
// most 5 % above its certificate's lower bound and at least 20 % fewer stops than the paper's
// greedy at the same target. The time limits are raised (the selection's doubled, the
// refinement searches' four times) so that the searches' deterministic budgets (work, nodes)
// decide, not a busy test machine's clock (the first search's work takes about 6 s of its 20 s
// here, a refinement search about 1 s of its 20 s). Seed 1: one of the five of seeds 0-6 proven
// optimal (docs/benchmarks.md): 14 stops, the greedy 19.
TEST(SmallHousePlan, TheDefaultSelectorMeetsItsBoundAndNeedsFewerStopsThanGreedy) {
  COVPLAN_SHARED_MODEL_OR_SKIP(path, "aws_small_house/aws_small_house_visual.ply");
  auto b = Convert(path, {});
  ASSERT_TRUE(b.ok()) << b.status();
  auto greedy = Plan(*b);
  ASSERT_TRUE(greedy.ok()) << greedy.status();
  v1::PlanOptions options;
  options.set_seed(1);
  options.set_mip_time_limit_s(60);
  auto req = ToPlanRequest(options, *b);
  ASSERT_TRUE(req.ok()) << req.status();
  req->viewpoints.refinement.search_time_limit_s = 20;  // 4 x its default, as the limit above
  Context ctx;
  auto mip = BuildPlan(*b, *req, ctx);
  ASSERT_TRUE(mip.ok()) << mip.status();
  const v1::PlanMetrics& g = greedy->plan.metrics();
  const v1::PlanMetrics& m = mip->plan.metrics();
  EXPECT_GE(g.observable_coverage_ratio(), 0.99);
  EXPECT_GE(m.observable_coverage_ratio(), 0.99);
  ASSERT_GT(m.viewpoint_lower_bound(), 0u);
  EXPECT_LE(m.viewpoint_count(), 1.05 * m.viewpoint_lower_bound())
      << m.viewpoint_count() << " stops, at least " << m.viewpoint_lower_bound();
  EXPECT_LE(m.viewpoint_count(), 0.8 * g.viewpoint_count())
      << m.viewpoint_count() << " stops against the greedy's " << g.viewpoint_count();
  std::cout << "small house at 99 %: mip " << m.viewpoint_count() << " stops (at least "
            << m.viewpoint_lower_bound() << (m.viewpoint_count_optimal() ? ", optimal" : "")
            << "), greedy " << g.viewpoint_count() << "\n";
}

// The office's floors are its IfcSpaces' (no slabs in the architectural model): the robot
// drives from the corridor into the offices through their open doors, and up the stairs
// (whose well the upper storey's space spans, bim_semantics.h) to do the same on Level 2.
TEST(OfficePlan, TheRoutePassesThroughDoorsOnBothLevels) {
  COVPLAN_SHARED_MODEL_OR_SKIP(path, "office_a/Office_A_20110811.ifc");
  auto b = Convert(path, {});
  ASSERT_TRUE(b.ok()) << b.status();
  auto r = Plan(*b);
  ASSERT_TRUE(r.ok()) << r.status();
  // Door footprints (from the IFC, doors are left out of the bundle's mesh).
  auto ifc = LoadIfc(path);
  ASSERT_TRUE(ifc.ok()) << ifc.status();
  std::map<uint32_t, Eigen::AlignedBox3f> doors;
  for (size_t t = 0; t < ifc->mesh.triangle_count(); ++t) {
    const uint32_t e = ifc->mesh.triangle_element[t];
    if (ifc->header.elements(e).ifc_class() != "IfcDoor") continue;
    for (int k = 0; k < 3; ++k) doors[e].extend(ifc->mesh.corner(t, k));
  }
  ASSERT_GT(doors.size(), 50u);
  std::map<std::string, std::set<uint32_t>> passed;  // by the door's IfcBuildingStorey
  const auto& route = r->plan.route();
  for (int i = 1; i < route.size(); ++i) {
    const Eigen::Vector3f a(route[i - 1].x(), route[i - 1].y(), route[i - 1].z());
    const Eigen::Vector3f d = Eigen::Vector3f(route[i].x(), route[i].y(), route[i].z()) - a;
    const int steps = static_cast<int>(std::ceil(d.norm() / 0.05f)) + 1;
    for (int s = 0; s <= steps; ++s) {
      const Eigen::Vector3f q =
          a + d * (static_cast<float>(s) / steps) + Eigen::Vector3f(0, 0, 0.5f);
      for (const auto& [e, box] : doors) {
        const int storey = ifc->header.elements(e).storey();
        if (box.contains(q) && storey >= 0) passed[ifc->header.storeys(storey).name()].insert(e);
      }
    }
  }
  for (const auto& [storey, ids] : passed) std::cout << storey << ": " << ids.size() << " doors\n";
  EXPECT_GE(passed["Level 1"].size(), 20u);
  EXPECT_GE(passed["Level 2"].size(), 20u);
  size_t upper_stops = 0;
  for (const auto& v : r->plan.viewpoints()) upper_stops += v.base_position().z() > 4.0;
  EXPECT_GT(upper_stops, 50u);
  const v1::CoverageReport& c = r->plan.coverage();
  ASSERT_EQ(c.storeys_size(), 2);
  for (const auto& s : c.storeys()) {
    EXPECT_GE(s.covered_count(), 0.98 * s.observable_count()) << s.name();
    EXPECT_GT(s.reachable_area_m2(), 1000.0) << s.name();
  }
  // Unreachable parts are floors (not the tops of the suspended ceilings at 2.6 m).
  for (const auto& u : c.unreachable_parts()) {
    EXPECT_NEAR(u.location().z(), u.elevation_m(), 0.3) << u.reason();
  }
  EXPECT_GE(r->plan.metrics().observable_coverage_ratio(), 0.99);
}

}  // namespace
}  // namespace covplan
