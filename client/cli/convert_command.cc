// `covplan convert MODEL`: the model stage (paper §III-A) from the command line. Converts (or
// loads from the cache) the ModelBundle, prints progress per step and a summary, and writes
// summary.json and a top-down PNG per storey into --out. Runs the third-party importers, so
// the server runs this command as a child process rather than in-process.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "client/cli/commands.h"
#include "client/cli/progress_printer.h"
#include "core/model/bundle_store.h"
#include "core/model/profile_loader.h"
#include "core/model/storey_map.h"
#include "core/util/file_io.h"

namespace covplan::cli {
namespace {

namespace fs = std::filesystem;

std::string DefaultCacheDir() {
  if (const char* e = std::getenv("COVPLAN_CACHE_DIR"); e != nullptr && *e) return e;
  if (const char* e = std::getenv("XDG_CACHE_HOME"); e != nullptr && *e) {
    return (fs::path(e) / "covplan").string();
  }
  if (const char* e = std::getenv("HOME"); e != nullptr && *e) {
    return (fs::path(e) / ".cache" / "covplan").string();
  }
  return ".covplan-cache";
}

bool ParseDoubles(const std::string& text, size_t count, std::vector<double>& out) {
  out.clear();
  for (auto part : absl::StrSplit(text, ',')) {
    char* end = nullptr;
    const std::string s(part);
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || end == nullptr || *end != '\0') return false;
    out.push_back(v);
  }
  return out.size() == count;
}

void SetVec(v1::Vec3* v, const std::vector<double>& d) {
  v->set_x(d[0]);
  v->set_y(d[1]);
  v->set_z(d[2]);
}

void PrintSummary(const CachedBundle& cached, const Context& ctx, const std::string& out_dir) {
  const auto& m = cached.bundle.manifest;
  const auto& s = m.stats();
  std::printf("\ncovplan convert: %s  (%s)\n", m.source_file().c_str(),
              cached.cache_hit ? "loaded from cache" : "converted");
  std::printf("  %-22s %llu (input %llu; %llu vertices merged, %llu degenerate removed)\n",
              "triangles", static_cast<unsigned long long>(s.triangle_count()),
              static_cast<unsigned long long>(s.input_triangle_count()),
              static_cast<unsigned long long>(s.merged_vertex_count()),
              static_cast<unsigned long long>(s.removed_degenerate_count()));
  std::printf("  %-22s %llu\n", "elements", static_cast<unsigned long long>(s.element_count()));
  std::printf("  %-22s %.2f x %.2f x %.2f m  (min %.2f, %.2f, %.2f)\n", "extent",
              s.bbox().max().x() - s.bbox().min().x(), s.bbox().max().y() - s.bbox().min().y(),
              s.bbox().max().z() - s.bbox().min().z(), s.bbox().min().x(), s.bbox().min().y(),
              s.bbox().min().z());
  std::printf("  %-22s %d\n", "storeys", s.storeys_size());
  for (const auto& st : s.storeys()) {
    std::printf("    #%d  z = %6.2f m   floor %8.1f m²   walkable %8.1f m²\n", st.index(),
                st.height_m(), st.floor_area_m2(), st.walkable_area_m2());
  }
  std::printf("  %-22s %.1f m² (%llu navmesh polygons, %llu tiles), robot '%s'\n", "walkable",
              s.walkable_area_m2(), static_cast<unsigned long long>(s.navmesh_polygon_count()),
              static_cast<unsigned long long>(s.navmesh_tile_count()),
              m.params().robot().name().c_str());
  std::printf("  %-22s %llu on %.1f m² (leaf %.3f m)\n", "target points",
              static_cast<unsigned long long>(s.target_point_count()), s.target_area_m2(),
              m.params().target_leaf_m());
  std::printf("  %-22s %llu (%.3f m)\n", "occupied voxels",
              static_cast<unsigned long long>(s.occupied_voxel_count()),
              m.params().octomap_resolution_m());
  std::printf("  %-22s %llu band voxels (%.3f m)\n", "distance field",
              static_cast<unsigned long long>(s.sdf_voxel_count()), m.params().sdf_voxel_m());
  std::printf("  seconds per step:\n");
  const auto& timings =
      cached.cache_hit ? ctx.timings() : std::vector<std::pair<std::string, double>>();
  if (cached.cache_hit) {
    for (const auto& [stage, sec] : timings) std::printf("    %-20s %8.2f\n", stage.c_str(), sec);
    std::printf("    (conversion when built:)\n");
  }
  double total = 0;
  for (const auto& t : m.timings()) {
    std::printf("    %-20s %8.2f\n", t.stage().c_str(), t.seconds());
    total += t.seconds();
  }
  std::printf("    %-20s %8.2f\n", "total", total);
  for (const auto& w : m.warnings()) std::printf("  warning: %s\n", w.c_str());
  std::printf("  bundle  %s\n  output  %s\n", cached.dir.c_str(), out_dir.c_str());
}

}  // namespace

Runner AddConvertCommand(CLI::App& app) {
  struct Options {
    std::string model, target_file, robot = "spot", out, cache, up_axis = "auto";
    std::vector<std::string> element_patterns, boxes;
    std::vector<int> storeys;
    std::string rotate, translate;
    double scale = 1.0;
    uint64_t seed = 0;
    double octomap_m = 0, sdf_m = 0, leaf_m = 0, density = 0, nav_cell_m = 0;
    bool double_sided = false, json = false, quiet = false, no_png = false;
  };
  auto o = std::make_shared<Options>();
  app.add_option("model", o->model, "building model: OBJ, PLY, STL, glTF/GLB, DAE, FBX or IFC2x3")
      ->required();
  app.add_option("--target", o->target_file,
                 "separate mesh of the surfaces to cover (default: the complete model)");
  app.add_option("--target-elements", o->element_patterns,
                 "cover only elements whose name matches this regex (repeatable)");
  app.add_option("--target-storeys", o->storeys, "cover only these storey indices")->delimiter(',');
  app.add_option("--target-box", o->boxes,
                 "cover only triangles inside xmin,ymin,zmin,xmax,ymax,zmax (repeatable)");
  app.add_option("--robot", o->robot, "robot profile name (data/robots/) or JSON file")
      ->capture_default_str();
  app.add_option("--out,-o", o->out,
                 "output folder for summary.json and storey PNGs "
                 "(default: covplan-out/<model name>)");
  app.add_option("--cache", o->cache,
                 "bundle cache folder (default: $COVPLAN_CACHE_DIR, $XDG_CACHE_HOME/covplan or "
                 "~/.cache/covplan)");
  app.add_option("--scale", o->scale, "scale factor applied first (0.001 for millimetres)")
      ->capture_default_str();
  app.add_option("--rotate", o->rotate, "rotation rx,ry,rz in degrees (R = Rz Ry Rx)");
  app.add_option("--translate", o->translate, "translation x,y,z in metres, applied last");
  app.add_option("--up-axis", o->up_axis,
                 "up axis of the file: auto (y for IFC/glTF/DAE/FBX, z otherwise), z or y")
      ->check(CLI::IsMember({"auto", "z", "y"}))
      ->capture_default_str();
  app.add_option("--seed", o->seed, "seed of the target sampling")->capture_default_str();
  app.add_option("--octomap-resolution", o->octomap_m, "OctoMap voxel, m (paper: 0.075)");
  app.add_option("--sdf-voxel", o->sdf_m, "distance field voxel, m (paper: 0.05)");
  app.add_option("--target-leaf", o->leaf_m, "target voxel filter leaf, m (paper: 0.1)");
  app.add_option("--target-density", o->density, "target samples per m² before the voxel filter");
  app.add_option("--navmesh-cell", o->nav_cell_m, "navmesh cell size, m (default 0.05)");
  app.add_flag("--double-sided-floors", o->double_sided,
               "also treat downward-wound horizontal faces as floors");
  app.add_flag("--json", o->json, "print the summary as JSON (the bundle manifest) on stdout");
  app.add_flag("--quiet,-q", o->quiet, "no progress output");
  app.add_flag("--no-png", o->no_png, "do not write the storey PNGs");

  return [o]() {
    v1::ConversionParams params;
    auto robot = LoadRobotProfile(o->robot);
    if (!robot.ok()) return Fail(std::string(robot.status().message()));
    *params.mutable_robot() = *robot;
    auto* t = params.mutable_transform();
    t->set_scale(o->scale);
    std::vector<double> v;
    if (!o->rotate.empty()) {
      if (!ParseDoubles(o->rotate, 3, v)) return Fail("--rotate needs rx,ry,rz (degrees)");
      SetVec(t->mutable_rotation_deg(), v);
    }
    if (!o->translate.empty()) {
      if (!ParseDoubles(o->translate, 3, v)) return Fail("--translate needs x,y,z (metres)");
      SetVec(t->mutable_translation_m(), v);
    }
    t->set_up_axis(o->up_axis == "z"   ? v1::UP_AXIS_Z
                   : o->up_axis == "y" ? v1::UP_AXIS_Y
                                       : v1::UP_AXIS_AUTO);
    auto* sel = params.mutable_target();
    sel->set_target_file(o->target_file);
    for (const auto& p : o->element_patterns) sel->add_element_patterns(p);
    for (int s : o->storeys) sel->add_storeys(s);
    for (const auto& b : o->boxes) {
      if (!ParseDoubles(b, 6, v)) return Fail("--target-box needs xmin,ymin,zmin,xmax,ymax,zmax");
      auto* box = sel->add_boxes();
      SetVec(box->mutable_min(), {v[0], v[1], v[2]});
      SetVec(box->mutable_max(), {v[3], v[4], v[5]});
    }
    params.set_seed(o->seed);
    params.set_octomap_resolution_m(o->octomap_m);
    params.set_sdf_voxel_m(o->sdf_m);
    params.set_target_leaf_m(o->leaf_m);
    params.set_target_samples_per_m2(o->density);
    params.set_navmesh_cell_m(o->nav_cell_m);
    params.set_double_sided_floors(o->double_sided);
    for (double x : {o->scale, o->octomap_m, o->sdf_m, o->leaf_m, o->density, o->nav_cell_m}) {
      if (x < 0 || !std::isfinite(x)) {
        return Fail(absl::StrFormat("sizes and densities must be finite and >= 0 (got %g)", x));
      }
    }

    ProgressPrinter printer(o->quiet || o->json);
    Context ctx = printer.MakeContext();
    const std::string cache = o->cache.empty() ? DefaultCacheDir() : o->cache;
    auto cached = LoadOrConvert(o->model, params, cache, ctx);
    if (!cached.ok()) return Fail(std::string(cached.status().message()));

    const std::string out =
        o->out.empty() ? (fs::path("covplan-out") / fs::path(o->model).stem()).string() : o->out;
    std::error_code ec;
    fs::create_directories(out, ec);
    if (ec) return Fail("cannot create output folder " + out + ": " + ec.message());
    const std::string json = ManifestJson(cached->bundle.manifest);
    if (auto s = WriteFileAtomic((fs::path(out) / "summary.json").string(), json); !s.ok()) {
      return Fail(std::string(s.message()));
    }
    const fs::path link = fs::path(out) / "bundle";
    fs::remove(link, ec);
    fs::create_directory_symlink(fs::absolute(cached->dir), link, ec);
    if (!o->no_png) {
      for (size_t i = 0; i < cached->bundle.storeys.size(); ++i) {
        const Image image = RenderStoreyMap(cached->bundle, static_cast<int>(i), 0, nullptr);
        const std::string png = (fs::path(out) / absl::StrFormat("storey_%d.png", i)).string();
        if (auto s = image.WritePng(png); !s.ok()) return Fail(std::string(s.message()));
      }
    }
    std::fflush(stderr);
    if (o->json) {
      std::printf("%s\n", json.c_str());
    } else {
      PrintSummary(*cached, ctx, out);
    }
    return 0;
  };
}

}  // namespace covplan::cli
