// Floor levels of a building: heights where much upward-facing area lies (paper §IV: the real
// building has two floors; BIM storeys are not trusted, exports often lack or misplace them).
//
// Method: histogram of the area of near-horizontal upward-facing triangles (normal z >= 0.9)
// by centroid height in 5 cm bins; bins are taken as levels in order of decreasing area if
// they hold at least min_area_m2 and min_fraction of the largest level's area (so the tops of
// walls are not a storey) and lie at least min_separation_m from every level already
// taken (a 0.5 m raised part is part of its storey, not a storey). A level's height is the
// area-weighted mean height of its bin and the two neighbours.
#ifndef COVPLAN_CORE_MODEL_STOREY_DETECTOR_H_
#define COVPLAN_CORE_MODEL_STOREY_DETECTOR_H_

#include <string>
#include <vector>

#include "core/model/triangle_mesh.h"

namespace covplan {

struct StoreyOptions {
  double min_area_m2 = 4.0;
  double min_fraction = 0.15;
  double min_separation_m = 1.8;
  double bin_m = 0.05;
  double level_tolerance_m = 0.3;  // a point within this below a level belongs to it
};

struct StoreyLevel {
  double height_m = 0.0;
  double floor_area_m2 = 0.0;
  double walkable_area_m2 = 0.0;  // filled in by the navmesh stage
  std::string name;               // the IfcBuildingStorey's (bim_semantics.h), else "storey N"
  std::string global_id;          // the IfcBuildingStorey's GlobalId (IFC input)
};

// Levels sorted by height; never empty for a valid mesh (falls back to the lowest surface).
std::vector<StoreyLevel> DetectStoreys(const TriangleMesh& mesh, const StoreyOptions& options);

// Index of the storey a point at height z belongs to: the highest level at or below
// z + tolerance; 0 below the lowest level.
int StoreyOf(const std::vector<StoreyLevel>& levels, double z, double tolerance_m = 0.3);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_STOREY_DETECTOR_H_
