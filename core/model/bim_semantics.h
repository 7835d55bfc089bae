// What the elements of an IFC model are for the robot (the model stage's semantic step, between
// LoadIfc and the transform): which ones navigate, which occlude, which may be targets, and
// which IfcBuildingStorey a floor level is.
//
// Defaults, as a site engineer expects of an inside plan (each with a switch in
// ConversionParams):
//   - IfcDoor leaves are left out (doors open; DOORS_CLOSED keeps them as modelled), and the
//     door's footprint at its lowest point becomes navigation-only floor (the threshold, which
//     the floors on either side of the wall do not cover);
//   - IfcSpace, IfcOpeningElement, IfcVirtualElement, IfcAnnotation and IfcGrid are never solid;
//     the floors of IfcSpaces (their downward faces, turned up) are navigation-only floor on
//     storeys without slabs of their own, so a model whose slabs live in another discipline's
//     file still has floors to drive on; where such a floor spans a stairwell (the space of
//     the storey a stair arrives at), it is cut open over the stair's flights and landings
//     (the convex hull of each stair's IfcStair/IfcStairFlight/IfcRamp/IfcRampFlight and
//     LANDING slabs), or it would be a lid without headroom over the flights;
//   - IfcSite (terrain) is left out unless site_terrain is set (an outside plan);
//   - suspended ceilings (IfcCovering CEILING) are solid but never walkable: their tops are
//     not floors (NeverWalkable);
//   - windows, railings, curtain walls, stairs, ramps and furniture stay solid; stairs and ramps
//     are walkable as far as the robot profile allows (the navmesh decides);
//   - furniture (IfcFurnishingElement, IfcFurniture, IfcSystemFurnitureElement) is not a target
//     unless furniture_targets is set.
// Thread safety: pure functions.
#ifndef COVPLAN_CORE_MODEL_BIM_SEMANTICS_H_
#define COVPLAN_CORE_MODEL_BIM_SEMANTICS_H_

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/model/ifc_loader.h"
#include "core/model/storey_detector.h"
#include "core/model/triangle_mesh.h"
#include "covplan/v1/bundle.pb.h"

namespace covplan {

struct BimGeometry {
  TriangleMesh solid;         // navigation, occlusion and targets (all element names kept)
  TriangleMesh space_floors;  // navigation only: IfcSpace floors and open doors' thresholds
  std::map<std::string, uint64_t> excluded_triangles_by_class;
};

BimGeometry ApplyBimSemantics(const IfcModel& model, const v1::ConversionParams& params);

// True when `ifc_class` is `query` or one of its standard-case subtypes (IfcWall matches
// IfcWall, IfcWallStandardCase and IfcWallElementedCase); case-insensitive.
bool IfcClassMatches(const std::string& ifc_class, const std::string& query);

// IfcStair, IfcStairFlight, IfcRamp or IfcRampFlight (with their standard cases).
bool IsStairOrRamp(const std::string& ifc_class);

// Per element of `elements` (aligned with the mesh's element names): may it be a target under
// the selection's IFC criteria (classes, GlobalIds, storey names of the containing
// IfcBuildingStorey) and the furniture rule? InvalidArgument names a class, GlobalId or storey
// name the model does not have, with what it has.
absl::StatusOr<std::vector<char>> BimTargetMask(
    const google::protobuf::RepeatedPtrField<v1::BimElement>& elements,
    const google::protobuf::RepeatedPtrField<v1::IfcStorey>& storeys,
    const v1::TargetSelection& selection, bool furniture_targets);

// Per triangle of `mesh`: 1 where the robot never drives although the face may point up, the
// top of a suspended ceiling (IfcCovering CEILING); the navmesh keeps it solid.
std::vector<char> NeverWalkable(const TriangleMesh& mesh,
                                const google::protobuf::RepeatedPtrField<v1::BimElement>& elements);

// The mesh without the triangles of roofs (IfcRoof, IfcSlab ROOF, IfcCovering ROOFING) and
// ceilings (IfcCovering CEILING): the input of storey detection, so the top of a roof or of a
// suspended ceiling is never taken for a floor level.
TriangleMesh WithoutRoofsAndCeilings(
    const TriangleMesh& mesh, const google::protobuf::RepeatedPtrField<v1::BimElement>& elements);

// Names the detected floor levels after the IfcBuildingStorey whose elements hold most of the
// upward-facing area within tolerance_m of each level, and removes roof levels (most of that
// area from IfcRoof, or IfcSlab / IfcCovering of type ROOF / ROOFING): a roof is not a storey.
// Levels no storey claims keep "storey N". Duplicate names get " (2)", " (3)", ...
void NameStoreysFromIfc(const TriangleMesh& mesh,
                        const google::protobuf::RepeatedPtrField<v1::BimElement>& elements,
                        const google::protobuf::RepeatedPtrField<v1::IfcStorey>& storeys,
                        std::vector<StoreyLevel>& levels, double tolerance_m = 0.3);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_BIM_SEMANTICS_H_
