// stops.geojson and the georeference behind it, checked against PROJ's own projections: the
// local tangent plane of IfcSite against PROJ's ellipsoidal orthographic projection about the
// site, IfcMapConversion against PROJ's UTM; the file parsed as GeoJSON.
#include "core/plan/geo_export.h"

#include <gtest/gtest.h>
#include <proj.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "tests/unit/plan/artificial_plan.h"

namespace covplan {
namespace {

constexpr double kLat = 41.8744, kLon = -87.6394;  // the duplex's IfcSite (Chicago)

// (x, y) metres -> (lon, lat) by a PROJ pipeline given as a string, inverse direction.
std::pair<double, double> ProjInverse(const std::string& definition, double x, double y) {
  PJ_CONTEXT* ctx = proj_context_create();
  PJ* p = proj_create(ctx, definition.c_str());
  EXPECT_NE(p, nullptr) << definition;
  const PJ_COORD c = proj_trans(p, PJ_INV, proj_coord(x, y, 0, 0));
  proj_destroy(p);
  proj_context_destroy(ctx);
  return {c.lp.lam / M_PI * 180, c.lp.phi / M_PI * 180};
}

v1::Georeference Site(double true_north_deg) {
  v1::Georeference g;
  g.set_has_site_location(true);
  g.set_latitude_deg(kLat);
  g.set_longitude_deg(kLon);
  g.set_elevation_m(180);
  g.set_true_north_deg(true_north_deg);
  return g;
}

TEST(Georeferencer, SiteLocationIsTheLocalTangentPlaneOfWgs84) {
  const Georeferencer geo(Site(0));
  ASSERT_TRUE(geo.ok());
  EXPECT_EQ(geo.source(), "IfcSite");
  const std::string ortho = "+proj=ortho +ellps=WGS84 +lat_0=41.8744 +lon_0=-87.6394";
  for (auto [x, y] : {std::pair{0.0, 0.0}, {35.0, -12.0}, {-80.0, 60.0}}) {
    const auto p = geo.ToWgs84(x, y, 2.5);
    ASSERT_TRUE(p.has_value());
    const auto [lon, lat] = ProjInverse(ortho, x, y);
    // 1e-8 degrees is about a millimetre.
    EXPECT_NEAR(p->longitude_deg, lon, 2e-8) << x << ", " << y;
    EXPECT_NEAR(p->latitude_deg, lat, 2e-8) << x << ", " << y;
    EXPECT_DOUBLE_EQ(p->height_m, 182.5);
  }
  // True north 30 degrees counter-clockwise from +y: 100 m that way is 100 m north.
  const Georeferencer turned(Site(30));
  const double t = 30 * M_PI / 180;
  const auto north = turned.ToWgs84(-100 * std::sin(t), 100 * std::cos(t), 0);
  const auto [lon, lat] =
      ProjInverse("+proj=ortho +ellps=WGS84 +lat_0=41.8744 +lon_0=-87.6394", 0, 100);
  EXPECT_NEAR(north->longitude_deg, lon, 2e-8);
  EXPECT_NEAR(north->latitude_deg, lat, 2e-8);
}

TEST(Georeferencer, MapConversionGoesThroughProj) {
  // The site's UTM zone 16N coordinates, from PROJ, as a file's IfcMapConversion would hold.
  PJ_CONTEXT* ctx = proj_context_create();
  PJ* to_32616 = proj_create_crs_to_crs(ctx, "EPSG:4326", "EPSG:32616", nullptr);
  ASSERT_NE(to_32616, nullptr) << "PROJ's database (proj-data) is missing";
  PJ* utm = proj_normalize_for_visualization(ctx, to_32616);
  proj_destroy(to_32616);
  ASSERT_NE(utm, nullptr);
  auto to_utm = [&](double lon, double lat) {
    const PJ_COORD c = proj_trans(utm, PJ_FWD, proj_coord(lon, lat, 0, 0));
    return std::pair<double, double>{c.xy.x, c.xy.y};
  };
  const auto [e0, n0] = to_utm(kLon, kLat);
  v1::Georeference g = Site(0);
  g.set_has_map_conversion(true);
  g.set_crs_name("EPSG:32616");
  g.set_eastings(e0);
  g.set_northings(n0);
  g.set_orthogonal_height(176);
  g.set_x_axis_abscissa(std::cos(M_PI / 6));  // the project's +x points 30 degrees north of east
  g.set_x_axis_ordinate(std::sin(M_PI / 6));
  g.set_scale(1);
  const Georeferencer geo(g);
  ASSERT_TRUE(geo.ok());
  EXPECT_EQ(geo.source(), "IfcMapConversion EPSG:32616");
  const auto origin = geo.ToWgs84(0, 0, 1);
  ASSERT_TRUE(origin.has_value());
  EXPECT_NEAR(origin->longitude_deg, kLon, 1e-9);
  EXPECT_NEAR(origin->latitude_deg, kLat, 1e-9);
  EXPECT_DOUBLE_EQ(origin->height_m, 177);
  // 20 m along the project's +x: 20 m at 30 degrees north of east on the grid.
  const auto p = geo.ToWgs84(20, 0, 0);
  const auto [e, n] = to_utm(p->longitude_deg, p->latitude_deg);
  EXPECT_NEAR(e - e0, 20 * std::cos(M_PI / 6), 1e-6);
  EXPECT_NEAR(n - n0, 20 * std::sin(M_PI / 6), 1e-6);
  EXPECT_NEAR(geo.north_rad(), -M_PI / 6, 1e-12);
  proj_destroy(utm);
  proj_context_destroy(ctx);

  // A CRS name that is not an authority code (PROJ would run it as a pipeline): not used.
  g.set_crs_name("+proj=pipeline +step +proj=unitconvert");
  const Georeferencer pipeline(g);
  EXPECT_EQ(pipeline.source(), "IfcSite");
  EXPECT_NE(pipeline.note().find("not an authority code"), std::string::npos);
  // A CRS PROJ does not know: the site's location instead, and a note saying why.
  g.set_crs_name("EPSG:999999");
  const Georeferencer fallback(g);
  EXPECT_EQ(fallback.source(), "IfcSite");
  EXPECT_NE(fallback.note().find("EPSG:999999"), std::string::npos);
}

TEST(StopsGeoJson, LocalWithoutGeoreferenceWgs84WithIt) {
  const ModelBundle& bundle = testing_util::ArtificialBundle();
  const PlanResult& plan = testing_util::ArtificialPlan();
  ASSERT_GT(plan.plan.viewpoints_size(), 1);
  const auto local = nlohmann::json::parse(StopsGeoJson(bundle, plan.plan));
  EXPECT_EQ(local["type"], "FeatureCollection");
  EXPECT_EQ(local["covplan"]["georeferenced"], false);
  EXPECT_EQ(local["covplan"]["frame_id"], plan.plan.frame_id());
  const auto& features = local["features"];
  ASSERT_EQ(features.size(), static_cast<size_t>(plan.plan.viewpoints_size() + 1));
  EXPECT_EQ(features[0]["geometry"]["type"], "LineString");
  EXPECT_EQ(features[0]["geometry"]["coordinates"].size(),
            static_cast<size_t>(plan.plan.route_size()));
  for (int k = 0; k < plan.plan.viewpoints_size(); ++k) {
    const auto& f = features[k + 1];
    EXPECT_EQ(f["geometry"]["type"], "Point");
    EXPECT_EQ(f["properties"]["order"], k + 1);
    EXPECT_NEAR(f["geometry"]["coordinates"][0].get<double>(),
                plan.plan.viewpoints(k).base_position().x(), 1e-9);
    EXPECT_FALSE(f["properties"].contains("bearing_deg"));
  }

  // The same plan on a georeferenced copy of the bundle's manifest: longitudes and latitudes
  // near the site, a bearing per stop.
  ModelBundle geo_bundle;
  geo_bundle.manifest = bundle.manifest;
  geo_bundle.storeys = bundle.storeys;
  *geo_bundle.manifest.mutable_georeference() = Site(0);
  const auto wgs = nlohmann::json::parse(StopsGeoJson(geo_bundle, plan.plan));
  EXPECT_EQ(wgs["covplan"]["georeferenced"], true);
  EXPECT_EQ(wgs["covplan"]["source"], "IfcSite");
  for (int k = 0; k < plan.plan.viewpoints_size(); ++k) {
    const auto& f = wgs["features"][k + 1];
    const auto& c = f["geometry"]["coordinates"];
    EXPECT_NEAR(c[0].get<double>(), kLon, 0.01);
    EXPECT_NEAR(c[1].get<double>(), kLat, 0.01);
    const auto& b = plan.plan.viewpoints(k).base_position();
    // North is +y: the latitude grows with y by 1 / (111.1 km per degree).
    EXPECT_NEAR((c[1].get<double>() - kLat) * 111090, b.y(), 0.05 + 1e-3 * std::abs(b.y()));
    const double bearing = f["properties"]["bearing_deg"];
    const double heading = f["properties"]["heading_deg"];  // ccw from +x (east)
    EXPECT_NEAR(std::remainder(bearing - (90 - heading), 360), 0, 0.01);
  }
}

}  // namespace
}  // namespace covplan
