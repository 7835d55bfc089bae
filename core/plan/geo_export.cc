#include "core/plan/geo_export.h"

#include <geodesic.h>
#include <proj.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <nlohmann/json.hpp>

#include "core/plan/robot_exports.h"
#include "core/util/utf8.h"

namespace covplan {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
// WGS 84 (NIMA TR8350.2): semi-major axis and flattening.
constexpr double kWgs84A = 6378137.0;
constexpr double kWgs84F = 1.0 / 298.257223563;

// The bearing from a to b on the WGS 84 ellipsoid, clockwise from north, degrees in [0, 360)
// (PROJ's geodesic, Karney 2013; a sphere's formula is off by up to 0.1 degree).
double BearingDeg(const GeoPoint& a, const GeoPoint& b) {
  geod_geodesic g;
  geod_init(&g, kWgs84A, kWgs84F);
  double s12 = 0, azi1 = 0, azi2 = 0;
  geod_inverse(&g, a.latitude_deg, a.longitude_deg, b.latitude_deg, b.longitude_deg, &s12, &azi1,
               &azi2);
  return azi1 < 0 ? azi1 + 360 : azi1;
}

}  // namespace

Georeferencer::Georeferencer(const v1::Georeference& g) : g_(g) {
  // Only an authority code (EPSG:25832): the name comes from an uploaded file, and PROJ would
  // also take a pipeline, WKT or grid references.
  const std::string& crs = g.crs_name();
  const size_t colon = crs.find(':');
  const bool code =
      colon != std::string::npos && colon > 0 && colon + 1 < crs.size() && crs.size() <= 32 &&
      std::all_of(crs.begin(), crs.begin() + colon,
                  [](char c) { return std::isalpha(static_cast<unsigned char>(c)); }) &&
      std::all_of(crs.begin() + colon + 1, crs.end(),
                  [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
  if (g.has_map_conversion() && !crs.empty() && !code) {
    note_ = "the IfcMapConversion's CRS '" + ToValidUtf8(crs, 100) +
            "' is not an authority code like EPSG:25832";
  }
  if (g.has_map_conversion() && code) {
    PJ_CONTEXT* ctx = proj_context_create();
    proj_log_level(ctx, PJ_LOG_NONE);
    PJ* p = proj_create_crs_to_crs(ctx, g.crs_name().c_str(), "EPSG:4326", nullptr);
    PJ* norm = p != nullptr ? proj_normalize_for_visualization(ctx, p) : nullptr;  // lon, lat
    if (p != nullptr) proj_destroy(p);
    if (norm != nullptr) {
      proj_context_ = ctx;
      proj_ = norm;
      const double h = std::hypot(g.x_axis_abscissa(), g.x_axis_ordinate());
      axis_a_ = h > 0 ? g.x_axis_abscissa() / h : 1;
      axis_b_ = h > 0 ? g.x_axis_ordinate() / h : 0;
      north_rad_ = std::atan2(-axis_b_, axis_a_);  // grid north: where the map's +N points here
      source_ = "IfcMapConversion " + g.crs_name();
      return;
    }
    proj_context_destroy(ctx);
    note_ =
        "PROJ does not know the IfcMapConversion's CRS '" + ToValidUtf8(g.crs_name(), 100) + "'";
  }
  if (g.has_site_location()) {
    north_rad_ = g.true_north_deg() * kDeg;
    source_ = "IfcSite";
  }
}

Georeferencer::~Georeferencer() {
  if (proj_ != nullptr) proj_destroy(static_cast<PJ*>(proj_));
  if (proj_context_ != nullptr) proj_context_destroy(static_cast<PJ_CONTEXT*>(proj_context_));
}

std::optional<GeoPoint> Georeferencer::ToWgs84(double x, double y, double z) const {
  if (proj_ != nullptr) {
    const double s = g_.scale() > 0 ? g_.scale() : 1;
    const double e = g_.eastings() + s * (axis_a_ * x - axis_b_ * y);
    const double n = g_.northings() + s * (axis_b_ * x + axis_a_ * y);
    const PJ_COORD out = proj_trans(static_cast<PJ*>(proj_), PJ_FWD, proj_coord(e, n, 0, 0));
    if (!std::isfinite(out.lp.lam) || !std::isfinite(out.lp.phi) || out.lp.lam == HUGE_VAL) {
      return std::nullopt;
    }
    return GeoPoint{out.lp.lam, out.lp.phi, g_.orthogonal_height() + z};
  }
  if (!g_.has_site_location()) return std::nullopt;
  // East and north of the origin, then the local tangent plane: metres per radian of latitude
  // and longitude from the meridian and prime-vertical radii of curvature at the origin.
  const double c = std::cos(north_rad_), sn = std::sin(north_rad_);
  const double east = x * c + y * sn, north = -x * sn + y * c;
  const double lat0 = g_.latitude_deg() * kDeg;
  const double e2 = kWgs84F * (2 - kWgs84F);
  const double w = std::sqrt(1 - e2 * std::sin(lat0) * std::sin(lat0));
  const double meridian = kWgs84A * (1 - e2) / (w * w * w);
  const double prime_vertical = kWgs84A / w;
  return GeoPoint{g_.longitude_deg() + east / (prime_vertical * std::cos(lat0)) / kDeg,
                  g_.latitude_deg() + north / meridian / kDeg, g_.elevation_m() + z};
}

std::string StopsGeoJson(const ModelBundle& bundle, const v1::Plan& plan) {
  using nlohmann::json;
  const Georeferencer geo(bundle.manifest.georeference());
  const MapTransform to_map(plan);  // local coordinates: the robot map's, else the plan's
  // Every point on the earth, or none: a file never mixes the two kinds of coordinates. The
  // route's points, then the stops' bases.
  std::vector<GeoPoint> earth;
  bool on_earth = geo.ok();
  auto place = [&](const v1::Vec3& p) {
    if (!on_earth) return;
    const auto g = geo.ToWgs84(p.x(), p.y(), p.z());
    if (g) earth.push_back(*g);
    on_earth = g.has_value();
  };
  for (const auto& p : plan.route()) place(p);
  for (const auto& v : plan.viewpoints()) place(v.base_position());
  // Point i of that sequence as GeoJSON coordinates.
  auto position = [&](size_t i, const v1::Vec3& p) -> json {
    if (!on_earth) {
      const Eigen::Vector3d m = to_map.Apply(p);
      return json::array({m.x(), m.y(), m.z()});
    }
    const GeoPoint& g = earth[i];
    return json::array({std::round(g.longitude_deg * 1e9) / 1e9,
                        std::round(g.latitude_deg * 1e9) / 1e9,
                        std::round(g.height_m * 1e4) / 1e4});
  };
  json features = json::array();
  json line = json::array();
  for (int i = 0; i < plan.route_size(); ++i) line.push_back(position(i, plan.route(i)));
  if (line.size() >= 2) {
    features.push_back(
        {{"type", "Feature"},
         {"geometry", {{"type", "LineString"}, {"coordinates", line}}},
         {"properties", {{"kind", "route"}, {"length_m", plan.metrics().path_length_m()}}}});
  }
  for (int k = 0; k < plan.viewpoints_size(); ++k) {
    const auto& v = plan.viewpoints(k);
    const std::string storey_name =
        v.storey() >= 0 && v.storey() < static_cast<int>(bundle.storeys.size())
            ? ToValidUtf8(bundle.storeys[v.storey()].name, 200)
            : "";
    const double heading = StopHeadingRad(plan, k);
    // In the frame of the local coordinates: the map's when aligned (georeferenced files carry
    // the plan frame's, and bearing_deg).
    const double heading_deg =
        std::remainder((on_earth ? heading : to_map.Heading(heading)) / kDeg, 360.0);
    json properties = {{"kind", "stop"},
                       {"order", k + 1},
                       {"storey", v.storey()},
                       {"storey_name", storey_name},
                       {"heading_deg", heading_deg},
                       {"new_targets", v.reward()},
                       {"visible_targets", v.visible_target_count()},
                       {"route_distance_m", v.route_distance_m()}};
    const size_t at = static_cast<size_t>(plan.route_size() + k);
    if (on_earth) {
      // The bearing of a metre along the heading, on the earth.
      const auto& b = v.base_position();
      const auto ahead = geo.ToWgs84(b.x() + std::cos(heading), b.y() + std::sin(heading), b.z());
      if (ahead) properties["bearing_deg"] = BearingDeg(earth[at], *ahead);
    }
    features.push_back(
        {{"type", "Feature"},
         {"geometry", {{"type", "Point"}, {"coordinates", position(at, v.base_position())}}},
         {"properties", properties}});
  }
  json about = {{"georeferenced", on_earth}};
  if (on_earth) {
    about["source"] = geo.source();
    about["crs"] =
        "WGS 84 (EPSG:4326) longitude and latitude in degrees; height in metres above the IFC's "
        "vertical datum (OrthogonalHeight or RefElevation), not above the ellipsoid";
  } else {
    about["frame_id"] = to_map.frame;
    about["crs"] =
        "local: the frame's x, y, z in metres (not WGS 84; RFC 7946 section 4: by "
        "prior arrangement)";
  }
  std::string note = geo.note();
  if (geo.ok() && !on_earth) {
    note += std::string(note.empty() ? "" : "; ") + geo.source() +
            " could not place every point on the earth: local coordinates";
  }
  if (!note.empty()) about["note"] = note;
  json collection = {{"type", "FeatureCollection"}, {"covplan", about}, {"features", features}};
  return collection.dump() + "\n";
}

}  // namespace covplan
