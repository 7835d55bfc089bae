// stops.geojson (RFC 7946): the route as a LineString and the stops as Points in visiting order,
// each with order, storey, storey_name, heading_deg (counter-clockwise from the frame's +x),
// new_targets, visible_targets and route_distance_m. Where the coordinates come from:
//
// - The IFC says where it lies (the bundle's Georeference): longitude, latitude (WGS 84) and
//   height. By IfcMapConversion, through PROJ from its projected CRS to EPSG:4326, when PROJ
//   knows the CRS; else by IfcSite's location (taken as the project origin's) on the local
//   tangent plane of the WGS 84 ellipsoid, north from TrueNorth. Stops then also carry
//   bearing_deg (clockwise from north).
// - Else local: the robot map's frame (the request's MapAlignment) or the plan's, in metres.
//   RFC 7946 allows another CRS only by prior arrangement, so the collection says so.
//
// The collection's foreign member "covplan" states {georeferenced, crs (how to read the
// coordinates), source (georeferenced) or frame_id (local), note (why a georeference in the
// file was not used)}. Heights on the earth are above the IFC's vertical datum.
#ifndef COVPLAN_CORE_PLAN_GEO_EXPORT_H_
#define COVPLAN_CORE_PLAN_GEO_EXPORT_H_

#include <optional>
#include <string>

#include "core/model/model_bundle.h"
#include "covplan/v1/plan.pb.h"

namespace covplan {

struct GeoPoint {
  double longitude_deg = 0, latitude_deg = 0, height_m = 0;
};

// The plan-frame point p on the earth by the georeference, and how ("IfcMapConversion EPSG:..."
// or "IfcSite"); none when `g` says nothing usable. One instance per thread: it holds a PROJ
// context.
class Georeferencer {
 public:
  explicit Georeferencer(const v1::Georeference& g);
  ~Georeferencer();
  Georeferencer(const Georeferencer&) = delete;
  Georeferencer& operator=(const Georeferencer&) = delete;

  bool ok() const { return !source_.empty(); }
  const std::string& source() const { return source_; }
  // Why the map conversion was not used (PROJ does not know the CRS), when it was not.
  const std::string& note() const { return note_; }
  std::optional<GeoPoint> ToWgs84(double x, double y, double z) const;
  // North in the plan's XY plane, counter-clockwise from +y, radians: geographic north
  // (TrueNorth) for IfcSite, the grid's north for IfcMapConversion.
  double north_rad() const { return north_rad_; }

 private:
  v1::Georeference g_;
  std::string source_, note_;
  double north_rad_ = 0;
  double axis_a_ = 1, axis_b_ = 0;  // IfcMapConversion: the project's +x on the map, unit
  void* proj_context_ = nullptr;    // PJ_CONTEXT*, PJ*: proj.h stays out of this header
  void* proj_ = nullptr;
};

std::string StopsGeoJson(const ModelBundle& bundle, const v1::Plan& plan);

}  // namespace covplan

#endif  // COVPLAN_CORE_PLAN_GEO_EXPORT_H_
