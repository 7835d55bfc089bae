// IFC through web-ifc (ifc_loader.h) and what the elements are for the robot (bim_semantics.h),
// on the real IFC2X3 and IFC4 files in ../shared/models.
#include "core/model/ifc_loader.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <map>
#include <set>

#include "absl/strings/str_replace.h"
#include "core/model/bim_semantics.h"
#include "core/model/navmesh_builder.h"
#include "core/model/profile_loader.h"
#include "core/util/file_io.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

constexpr char kHouse[] = "ifcopenhouse_ifc4/IfcOpenHouse_IFC4.ifc";
constexpr char kDuplex[] = "duplex_apartment/Duplex_A_20110907.ifc";

std::map<std::string, size_t> TrianglesByClass(const IfcModel& m) {
  std::map<std::string, size_t> n;
  for (uint32_t e : m.mesh.triangle_element) ++n[m.header.elements(e).ifc_class()];
  return n;
}

TEST(IfcLoader, Ifc4HouseLoadsWholeWithItsElements) {
  COVPLAN_SHARED_MODEL_OR_SKIP(path, kHouse);
  auto m = LoadIfc(path);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->header.schema(), "IFC4");
  EXPECT_EQ(m->mesh.triangle_count(), 1098u);  // all of web-ifc's triangles (assimp: 780)
  EXPECT_EQ(m->mesh.element_names.size(), static_cast<size_t>(m->header.elements_size()));
  const auto by_class = TrianglesByClass(*m);
  for (const char* c : {"IfcWallStandardCase", "IfcSlab", "IfcDoor", "IfcStairFlight", "IfcSite"}) {
    EXPECT_GT(by_class.count(c), 0u) << c;
  }
  std::set<std::string> ids;
  for (const auto& e : m->header.elements()) {
    EXPECT_EQ(e.global_id().size(), 22u) << e.ifc_class();
    ids.insert(e.global_id());
    // The house's one IfcBuildingStorey holds every element but the site, which holds it.
    EXPECT_EQ(e.storey(), e.ifc_class() == "IfcSite" ? -1 : 0) << e.ifc_class();
  }
  EXPECT_EQ(ids.size(), static_cast<size_t>(m->header.elements_size()));
  // Z up, metres: the house stands on z = 0 and is a few metres tall.
  Eigen::Vector3f lo, hi;
  m->mesh.Bounds(lo, hi);
  EXPECT_GT(hi.z(), 3.0f);
  EXPECT_LT(hi.z(), 10.0f);
}

// IFC4X3 (the schema of IFC 4.3 exporters): the IFC4 house as an IFC4X3_ADD2 file, its
// IfcWallStandardCase (gone in IFC4X3) written as IfcWall, made here from the shared file.
TEST(IfcLoader, Ifc4x3LoadsWhole) {
  COVPLAN_SHARED_MODEL_OR_SKIP(path, kHouse);
  auto text = ReadFile(path);
  ASSERT_TRUE(text.ok()) << text.status();
  std::string ifc =
      absl::StrReplaceAll(*text, {{"FILE_SCHEMA(('IFC4'));", "FILE_SCHEMA(('IFC4X3_ADD2'));"},
                                  {"IFCWALLSTANDARDCASE(", "IFCWALL("}});
  ASSERT_NE(ifc, *text);
  auto m = LoadIfc(testing_util::WriteInFreshDir("ifc4x3", "house.ifc", ifc));
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->header.schema(), "IFC4X3_ADD2");
  EXPECT_EQ(m->mesh.triangle_count(), 1098u);
  const auto by_class = TrianglesByClass(*m);
  EXPECT_EQ(by_class.count("IfcWallStandardCase"), 0u);
  for (const char* c : {"IfcWall", "IfcSlab", "IfcDoor", "IfcStairFlight"}) {
    EXPECT_GT(by_class.count(c), 0u) << c;
  }
}

// IFC4's IfcMapConversion, added here to the shared house (millimetres) with a CRS in metres:
// eastings in the map's unit, Scale from the project's millimetres to it.
TEST(IfcLoader, MapConversionInTheCrsUnitsWithTrueNorth) {
  COVPLAN_SHARED_MODEL_OR_SKIP(path, kHouse);
  auto text = ReadFile(path);
  ASSERT_TRUE(text.ok()) << text.status();
  std::string ifc = *text;
  // The house's TrueNorth, #6 = (0., 1.), turned 30 degrees counter-clockwise.
  const std::string north = "#6=IFCDIRECTION((0.,1.));";
  ASSERT_NE(ifc.find(north), std::string::npos);
  ifc.replace(ifc.find(north), north.size(), "#6=IFCDIRECTION((-0.5,0.8660254037844386));");
  const size_t end = ifc.rfind("ENDSEC;");
  ASSERT_NE(end, std::string::npos);
  ifc.insert(end,
             "#990000=IFCSIUNIT(*,.LENGTHUNIT.,$,.METRE.);\n"
             "#990001=IFCPROJECTEDCRS('EPSG:25832',$,$,$,$,$,#990000);\n"
             "#990002=IFCMAPCONVERSION(#11,#990001,500123.25,5700456.5,101.5,0.8660254,0.5,"
             "0.001);\n");
  auto m = LoadIfc(testing_util::WriteInFreshDir("ifc_map", "house.ifc", ifc));
  ASSERT_TRUE(m.ok()) << m.status();
  const auto& geo = m->header.georeference();
  ASSERT_TRUE(geo.has_map_conversion());
  EXPECT_EQ(geo.crs_name(), "EPSG:25832");
  EXPECT_DOUBLE_EQ(geo.eastings(), 500123.25);
  EXPECT_DOUBLE_EQ(geo.northings(), 5700456.5);
  EXPECT_DOUBLE_EQ(geo.orthogonal_height(), 101.5);
  EXPECT_NEAR(geo.scale(), 1.0, 1e-12);  // map metres per model metre
  EXPECT_NEAR(geo.x_axis_ordinate(), 0.5, 1e-12);
  EXPECT_FALSE(geo.has_site_location());        // the house's site has no RefLatitude
  EXPECT_NEAR(geo.true_north_deg(), 30, 1e-9);  // TrueNorth turned to (-sin 30°, cos 30°)
}

TEST(IfcLoader, Ifc2x3StoreysAndContainment) {
  COVPLAN_SHARED_MODEL_OR_SKIP(path, kDuplex);
  auto m = LoadIfc(path);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->header.schema(), "IFC2X3");
  std::map<std::string, double> elevation;
  for (const auto& s : m->header.storeys()) elevation[s.name()] = s.elevation_m();
  ASSERT_EQ(elevation.count("Level 1"), 1u);
  ASSERT_EQ(elevation.count("Level 2"), 1u);
  EXPECT_NEAR(elevation["Level 1"], 0.0, 1e-6);
  EXPECT_NEAR(elevation["Level 2"], 3.1, 1e-6);
  // IfcSite's location: 41° 52' 27.84" N, 87° 38' 21.839999" W (Chicago), no TrueNorth.
  const auto& geo = m->header.georeference();
  EXPECT_TRUE(geo.has_site_location());
  EXPECT_NEAR(geo.latitude_deg(), 41 + 52 / 60.0 + 27.84 / 3600, 1e-9);
  EXPECT_NEAR(geo.longitude_deg(), -(87 + 38 / 60.0 + 21.839999 / 3600), 1e-9);
  EXPECT_DOUBLE_EQ(geo.true_north_deg(), 0);
  EXPECT_FALSE(geo.has_map_conversion());
  // Every door is contained in a storey; the stair flights through their stair.
  for (const auto& e : m->header.elements()) {
    if (e.ifc_class() == "IfcDoor" || e.ifc_class() == "IfcStairFlight") {
      EXPECT_GE(e.storey(), 0) << e.global_id();
    }
  }
}

TEST(IfcLoader, NotAnIfcFileIsRefusedClearly) {
  const std::string path = testing_util::WriteInFreshDir("ifc_garbage", "model.ifc", "solid x\n");
  auto m = LoadIfc(path);
  ASSERT_EQ(m.status().code(), absl::StatusCode::kInvalidArgument) << m.status();
  EXPECT_NE(m.status().message().find("not an IFC file"), std::string::npos) << m.status();
}

TEST(IfcLoader, MissingNodeSaysWhatToInstall) {
  COVPLAN_SHARED_MODEL_OR_SKIP(path, kHouse);
  ::setenv("COVPLAN_NODE", "/nonexistent/node", 1);
  auto m = LoadIfc(path);
  ::unsetenv("COVPLAN_NODE");
  ASSERT_EQ(m.status().code(), absl::StatusCode::kFailedPrecondition) << m.status();
  EXPECT_NE(m.status().message().find("Node.js"), std::string::npos) << m.status();
}

TEST(IfcLoader, DamagedReaderOutputIsDataLoss) {
  EXPECT_EQ(DecodeIfcExport("").status().code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(DecodeIfcExport("CPIFC001").status().code(), absl::StatusCode::kDataLoss);
  std::string bytes = "CPIFC001";
  const std::string json = R"({"elements":[{"global_id":"a"}]})";
  const uint64_t n = json.size();
  bytes.append(reinterpret_cast<const char*>(&n), 8).append(json);
  const uint64_t one = 1, zero = 0;
  bytes.append(reinterpret_cast<const char*>(&zero), 8);  // no vertices
  bytes.append(reinterpret_cast<const char*>(&one), 8);   // one triangle
  const uint32_t tri[3] = {0, 1, 2};
  bytes.append(reinterpret_cast<const char*>(tri), 12);
  bytes.append(reinterpret_cast<const char*>(&one), 8);
  const uint32_t element = 0;
  bytes.append(reinterpret_cast<const char*>(&element), 4);
  auto m = DecodeIfcExport(bytes);
  ASSERT_EQ(m.status().code(), absl::StatusCode::kDataLoss);  // vertex indices out of range
  EXPECT_NE(m.status().message().find("bad vertex"), std::string::npos) << m.status();
}

TEST(BimSemantics, DoorsOpenByDefaultClosedOnRequest) {
  COVPLAN_SHARED_MODEL_OR_SKIP(path, kDuplex);
  auto m = LoadIfc(path);
  ASSERT_TRUE(m.ok()) << m.status();
  v1::ConversionParams params;
  const BimGeometry open = ApplyBimSemantics(*m, params);
  params.set_doors(v1::DOORS_CLOSED);
  const BimGeometry closed = ApplyBimSemantics(*m, params);
  const size_t doors = TrianglesByClass(*m).at("IfcDoor");
  EXPECT_EQ(open.excluded_triangles_by_class.at("IfcDoor"), doors);
  EXPECT_EQ(closed.excluded_triangles_by_class.count("IfcDoor"), 0u);
  EXPECT_EQ(closed.solid.triangle_count(), open.solid.triangle_count() + doors);
  // Spaces never occlude; this model has slabs on every storey, so the navigation-only floor
  // is the thresholds of the open doors alone: two triangles each, facing up.
  EXPECT_GT(open.excluded_triangles_by_class.at("IfcSpace"), 0u);
  std::set<uint32_t> door_elements;
  for (size_t t = 0; t < m->mesh.triangle_count(); ++t) {
    const uint32_t e = m->mesh.triangle_element[t];
    if (m->header.elements(e).ifc_class() == "IfcDoor") door_elements.insert(e);
  }
  ASSERT_EQ(open.space_floors.triangle_count(), 2 * door_elements.size());
  for (size_t t = 0; t < open.space_floors.triangle_count(); ++t) {
    EXPECT_GT(open.space_floors.area_normal(t).z(), 0.0f);
    EXPECT_TRUE(door_elements.count(open.space_floors.triangle_element[t]));
  }
  EXPECT_EQ(closed.space_floors.triangle_count(), 0u);
}

TEST(BimSemantics, ClassesMatchTheirStandardCases) {
  EXPECT_TRUE(IfcClassMatches("IfcWallStandardCase", "IfcWall"));
  EXPECT_TRUE(IfcClassMatches("IfcWall", "ifcwall"));
  EXPECT_TRUE(IfcClassMatches("IfcSlabElementedCase", "IfcSlab"));
  EXPECT_FALSE(IfcClassMatches("IfcWall", "IfcWallStandardCase"));
  EXPECT_FALSE(IfcClassMatches("IfcStairFlight", "IfcStair"));
}

TEST(BimSemantics, TargetMaskByClassGlobalIdStoreyAndFurniture) {
  google::protobuf::RepeatedPtrField<v1::BimElement> elements;
  google::protobuf::RepeatedPtrField<v1::IfcStorey> storeys;
  storeys.Add()->set_name("Level 1");
  storeys.Add()->set_name("Level 2");
  auto add = [&](const char* id, const char* cls, int storey) {
    auto* e = elements.Add();
    e->set_global_id(id);
    e->set_ifc_class(cls);
    e->set_storey(storey);
  };
  add("wall1", "IfcWallStandardCase", 0);
  add("wall2", "IfcWall", 1);
  add("chair", "IfcFurnishingElement", 0);
  add("slab", "IfcSlab", 1);
  v1::TargetSelection sel;
  auto mask = BimTargetMask(elements, storeys, sel, false);
  ASSERT_TRUE(mask.ok());
  EXPECT_EQ(*mask, (std::vector<char>{1, 1, 0, 1}));  // furniture is not a target by default
  EXPECT_EQ(*BimTargetMask(elements, storeys, sel, true), (std::vector<char>{1, 1, 1, 1}));
  sel.add_ifc_classes("IfcWall");
  EXPECT_EQ(*BimTargetMask(elements, storeys, sel, false), (std::vector<char>{1, 1, 0, 0}));
  sel.add_storey_names("level 2");
  EXPECT_EQ(*BimTargetMask(elements, storeys, sel, false), (std::vector<char>{0, 1, 0, 0}));
  v1::TargetSelection by_id;
  by_id.add_global_ids("chair");  // asked for by id: furniture too
  EXPECT_EQ(*BimTargetMask(elements, storeys, by_id, false), (std::vector<char>{0, 0, 1, 0}));

  v1::TargetSelection bad;
  bad.add_ifc_classes("IfcWal");
  auto s = BimTargetMask(elements, storeys, bad, false).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("IfcWallStandardCase"), std::string::npos) << s;  // lists classes
  bad.Clear();
  bad.add_storey_names("Level 3");
  s = BimTargetMask(elements, storeys, bad, false).status();
  EXPECT_NE(s.message().find("'Level 1', 'Level 2'"), std::string::npos) << s;
  bad.Clear();
  bad.add_global_ids("nope");
  s = BimTargetMask(elements, storeys, bad, false).status();
  EXPECT_NE(s.message().find("nope"), std::string::npos) << s;
}

// A slab-less model (floors only as IfcSpaces): the upper space spans the stairwell, so its
// floor would be a lid 0 m to 3 m over the flight. It is cut open over the flight; the floor
// at the flight's foot and the rest of the upper floor stay, and the robot climbs to it.
TEST(BimSemantics, SpaceFloorsAreOpenOverStairs) {
  IfcModel m;
  auto* lower = m.header.add_elements();
  lower->set_ifc_class("IfcSpace");
  lower->set_storey(0);
  auto* upper = m.header.add_elements();
  upper->set_ifc_class("IfcSpace");
  upper->set_storey(1);
  auto* flight = m.header.add_elements();
  flight->set_ifc_class("IfcStairFlight");
  flight->set_storey(0);
  m.header.add_storeys()->set_name("Level 1");
  m.header.add_storeys()->set_name("Level 2");
  m.mesh.element_names = {"lower", "upper", "flight"};
  const auto quad = [&](std::array<Eigen::Vector3f, 4> c, uint32_t element) {
    const auto base = static_cast<uint32_t>(m.mesh.vertices.size());
    m.mesh.vertices.insert(m.mesh.vertices.end(), c.begin(), c.end());
    m.mesh.triangles.push_back({base, base + 1, base + 2});
    m.mesh.triangles.push_back({base, base + 2, base + 3});
    m.mesh.triangle_element.insert(m.mesh.triangle_element.end(), 2, element);
  };
  // The spaces' bottom faces (outward normals down), 10 x 10 m at z 0 and 3.
  for (uint32_t e : {0u, 1u}) {
    const float z = e == 0 ? 0.0f : 3.0f;
    quad({Eigen::Vector3f(0, 0, z), {0, 10, z}, {10, 10, z}, {10, 0, z}}, e);
  }
  // The flight: 1.2 m wide, rising 3 m over 8 m (21 degrees), from y = 1 to y = 9.
  quad({Eigen::Vector3f(4, 1, 0), {5.2f, 1, 0}, {5.2f, 9, 3}, {4, 9, 3}}, 2);

  v1::ConversionParams params;
  const BimGeometry g = ApplyBimSemantics(m, params);
  double lower_m2 = 0, upper_m2 = 0;
  for (size_t t = 0; t < g.space_floors.triangle_count(); ++t) {
    ASSERT_GT(g.space_floors.area_normal(t).z(), 0.0f);
    const Eigen::Vector3f c = g.space_floors.centroid(t);
    const double a = 0.5 * g.space_floors.area_normal(t).norm();
    (c.z() < 1 ? lower_m2 : upper_m2) += a;
    if (c.z() > 1) {
      EXPECT_FALSE(c.x() > 4 && c.x() < 5.2f && c.y() > 1 && c.y() < 9) << c.transpose();
    }
  }
  EXPECT_NEAR(lower_m2, 100.0, 1e-3);
  EXPECT_NEAR(upper_m2, 100.0 - 1.2 * 8, 1e-3);

  TriangleMesh nav = g.solid;
  nav.Append(g.space_floors);
  NavMeshOptions options;
  options.agent = {0.3, 1.0, 0.2, 30.0};
  Context ctx;
  auto navmesh = BuildNavMesh(nav, options, ctx);
  ASSERT_TRUE(navmesh.ok()) << navmesh.status();
  auto below = (*navmesh)->Snap({2, 2, 0}, 0.5);
  auto above = (*navmesh)->Snap({8, 8, 3}, 0.5);
  ASSERT_TRUE(below.ok() && above.ok());
  EXPECT_GT(above->position.z(), 2.5f);
  EXPECT_TRUE((*navmesh)->Connected(below->polygon, above->polygon));
}

// A suspended ceiling's top faces up but is no floor: the navmesh keeps it solid, never walkable.
TEST(BimSemantics, CeilingTopsAreNeverWalkable) {
  TriangleMesh mesh = testing_util::MakeBox({0, 0, -0.2f}, {8, 8, 0}, "slab");
  mesh.Append(testing_util::MakeBox({0, 0, 2.5f}, {8, 8, 2.55f}, "ceiling"));
  google::protobuf::RepeatedPtrField<v1::BimElement> elements;
  for (const auto& name : mesh.element_names) {
    auto* e = elements.Add();
    e->set_global_id(name);
    e->set_ifc_class(name == "slab" ? "IfcSlab" : "IfcCovering");
    e->set_predefined_type(name == "slab" ? "FLOOR" : "CEILING");
  }
  const std::vector<char> never = NeverWalkable(mesh, elements);
  ASSERT_EQ(never.size(), mesh.triangle_count());
  for (size_t t = 0; t < never.size(); ++t) {
    EXPECT_EQ(never[t] != 0, mesh.element_names[mesh.triangle_element[t]] == "ceiling");
  }
  NavMeshOptions options;
  options.agent = {0.3, 1.0, 0.2, 30.0};
  const auto highest = [&](const NavMeshOptions& o) {
    Context ctx;
    auto navmesh = BuildNavMesh(mesh, o, ctx);
    EXPECT_TRUE(navmesh.ok()) << navmesh.status();
    float z = -1;
    for (const auto& p : (*navmesh)->Polygons()) z = std::max(z, p.centroid.z());
    return z;
  };
  EXPECT_GT(highest(options), 2.5f);  // without the mask, the robot would drive on it
  options.never_walkable = never;
  EXPECT_LT(highest(options), 0.1f);
}

// The whole model stage on the duplex: storeys named after IfcBuildingStorey, the roof is not
// one, doors are left out, furniture is no target, and selection by storey name works.
TEST(BimSemantics, DuplexConvertsWithNamedStoreys) {
  COVPLAN_SHARED_MODEL_OR_SKIP(path, kDuplex);
  v1::ConversionParams params;
  *params.mutable_robot() = *LoadRobotProfile("spot");
  params.set_target_leaf_m(0.3);
  params.set_octomap_resolution_m(0.2);
  params.set_sdf_voxel_m(0.2);
  Context ctx;
  auto b = ConvertModel(path, params, ctx);
  ASSERT_TRUE(b.ok()) << b.status();
  ASSERT_EQ(b->storeys.size(), 2u);  // Level 1 and Level 2; no roof storey
  EXPECT_EQ(b->storeys[0].name, "Level 1");
  EXPECT_EQ(b->storeys[1].name, "Level 2");
  EXPECT_NEAR(b->storeys[1].height_m, 3.1, 0.1);
  EXPECT_EQ(b->manifest.ifc_schema(), "IFC2X3");
  EXPECT_GT(b->manifest.excluded_triangles_by_class().at("IfcDoor"), 0u);
  Eigen::Vector3f lo, hi;
  b->mesh.Bounds(lo, hi);
  EXPECT_NEAR(hi.z() - lo.z(), 8.18, 0.1);  // the building without its spaces
  for (const auto& t : b->targets) {
    const std::string& id = b->target_element_names[t.element];
    for (const auto& e : b->manifest.elements()) {
      if (e.global_id() == id) {
        EXPECT_NE(e.ifc_class(), "IfcFurnishingElement");
      }
    }
  }
  const size_t all_targets = b->targets.size();
  params.mutable_target()->add_storey_names("Level 2");
  Context ctx2;
  auto upper = ConvertModel(path, params, ctx2);
  ASSERT_TRUE(upper.ok()) << upper.status();
  EXPECT_LT(upper->targets.size(), all_targets / 2);
  for (const auto& t : upper->targets) EXPECT_GT(t.position.z(), 2.5f);
}

}  // namespace
}  // namespace covplan
