// Why a storey cannot be reached (internal/unreachable_diagnosis.h), on a hand-made IFC-like
// bundle: one straight flight of 12 risers of 0.17 m from Level 1 to Level 2.
#include "core/plan/internal/unreachable_diagnosis.h"

#include <gtest/gtest.h>

#include "core/model/profile_loader.h"
#include "core/model/ray_scene.h"
#include "tests/support/test_meshes.h"

namespace covplan::internal {
namespace {

constexpr int kRisers = 12;
constexpr float kRiserM = 0.17f, kGoingM = 0.28f, kWidthM = 1.2f;

// Treads and risers as boxes of element 0 (IfcStairFlight), and optionally a slab (element 1)
// whose underside is `lid_z` over the middle of the flight.
ModelBundle StairBundle(std::optional<float> lid_z, double riser_m = kRiserM) {
  ModelBundle b;
  b.mesh.element_names = {"flight", "lid"};
  auto* flight = b.manifest.add_elements();
  flight->set_ifc_class("IfcStairFlight");
  flight->set_name("Stair");
  flight->set_global_id("flight");
  auto* lid = b.manifest.add_elements();
  lid->set_ifc_class("IfcSlab");
  lid->set_global_id("lid");
  for (int i = 0; i < kRisers; ++i) {
    TriangleMesh step = testing_util::MakeBox(
        Eigen::Vector3f(0, i * kGoingM, 0),
        Eigen::Vector3f(kWidthM, (i + 1) * kGoingM, static_cast<float>((i + 1) * riser_m)),
        "flight");
    b.mesh.Append(step);
  }
  if (lid_z) {
    b.mesh.Append(testing_util::MakeBox(Eigen::Vector3f(-1, 4 * kGoingM, *lid_z),
                                        Eigen::Vector3f(kWidthM + 1, 8 * kGoingM, *lid_z + 0.2f),
                                        "lid"));
  }
  v1::ConversionParams params;
  *params.mutable_robot() = *LoadRobotProfile("spot");  // height 1.0 m, step 0.2 m
  params.set_navmesh_cell_height_m(0.02);
  *b.manifest.mutable_params() = params;
  b.storeys.resize(2);
  b.storeys[0].name = "Level 1";
  b.storeys[1].name = "Level 2";
  b.storeys[1].height_m = kRisers * riser_m;
  b.rays = *RayScene::Build(b.mesh);
  return b;
}

UnreachablePart UpperPart() {
  UnreachablePart p;
  p.storey = 1;
  p.area_m2 = 20;
  p.centre = Eigen::Vector3f(0.6f, 5.0f, kRisers * kRiserM);
  return p;
}

TEST(UnreachableDiagnosis, LowHeadroomOverTheFlightNamesHeightM) {
  // The lid's underside 1.6 m up, over treads 4..7 (tops at 0.85 to 1.36 m).
  const ModelBundle b = StairBundle(1.6f);
  const auto [reason, limit] = DiagnoseUnreachable(b, UpperPart(), 0, false);
  EXPECT_EQ(limit, "height_m") << reason;
  EXPECT_NE(reason.find("headroom"), std::string::npos) << reason;
  EXPECT_NE(reason.find("0.24 m of headroom"), std::string::npos) << reason;  // 1.6 - 1.36
}

TEST(UnreachableDiagnosis, AStairWithinEveryLimitSaysSoWithItsMeasures) {
  const ModelBundle b = StairBundle(3.5f);  // 3.5 - 1.36 m over the highest tread below
  const auto [reason, limit] = DiagnoseUnreachable(b, UpperPart(), 0, false);
  EXPECT_EQ(limit, "") << reason;
  EXPECT_NE(reason.find("risers of 0.17 m"), std::string::npos) << reason;
  EXPECT_NE(reason.find("headroom 2.14 m"), std::string::npos) << reason;
  const ModelBundle open = StairBundle(std::nullopt);
  EXPECT_NE(DiagnoseUnreachable(open, UpperPart(), 0, false).first.find("open above"),
            std::string::npos);
}

TEST(UnreachableDiagnosis, HighRisersNameMaxStepM) {
  const ModelBundle b = StairBundle(std::nullopt, 0.25);
  UnreachablePart part = UpperPart();
  part.centre.z() = kRisers * 0.25f;
  const auto [reason, limit] = DiagnoseUnreachable(b, part, 0, false);
  EXPECT_EQ(limit, "max_step_m") << reason;
  EXPECT_NE(reason.find("risers of 0.25 m"), std::string::npos) << reason;
}

}  // namespace
}  // namespace covplan::internal
