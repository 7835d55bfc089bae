// `covplan convert MODEL`: the model stage (paper §III-A) from the command line. Converts (or
// loads from the cache) the ModelBundle, prints progress per step and a summary, and writes
// summary.json and a top-down PNG per storey into --out. Runs the third-party importers, so
// the server runs this command as a child process rather than in-process.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include "absl/strings/str_format.h"
#include "client/cli/commands.h"
#include "client/cli/model_flags.h"
#include "client/cli/progress_printer.h"
#include "core/model/bundle_store.h"
#include "core/model/storey_map.h"
#include "core/util/file_io.h"

namespace covplan::cli {
namespace {

namespace fs = std::filesystem;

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
  if (!m.ifc_schema().empty()) {
    std::string left_out;
    for (const auto& [cls, n] : m.excluded_triangles_by_class()) {
      left_out += absl::StrFormat("%s%s %llu", left_out.empty() ? "" : ", ", cls,
                                  static_cast<unsigned long long>(n));
    }
    std::printf("  %-22s %s, %d IfcBuildingStoreys; triangles left out: %s\n", "IFC",
                m.ifc_schema().c_str(), m.ifc_storeys_size(),
                left_out.empty() ? "none" : left_out.c_str());
  }
  std::printf("  %-22s %.2f x %.2f x %.2f m  (min %.2f, %.2f, %.2f)\n", "extent",
              s.bbox().max().x() - s.bbox().min().x(), s.bbox().max().y() - s.bbox().min().y(),
              s.bbox().max().z() - s.bbox().min().z(), s.bbox().min().x(), s.bbox().min().y(),
              s.bbox().min().z());
  std::printf("  %-22s %d\n", "storeys", s.storeys_size());
  for (const auto& st : s.storeys()) {
    std::printf("    #%d  z = %6.2f m   floor %8.1f m²   walkable %8.1f m²   %s\n", st.index(),
                st.height_m(), st.floor_area_m2(), st.walkable_area_m2(), st.name().c_str());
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

Runner AddConvertCommand(flags::Command app) {
  struct Options {
    std::string out;
    bool json = false, quiet = false, no_png = false;
  };
  auto model = AddModelFlags(app);
  auto o = std::make_shared<Options>();
  app.Option("--out,-o", o->out,
             "output folder for summary.json and storey PNGs "
             "(default: covplan-out/<model name>)");
  app.Flag("--json", o->json, "print the summary as JSON (the bundle manifest) on stdout");
  app.Flag("--quiet,-q", o->quiet, "no progress output");
  app.Flag("--no-png", o->no_png, "do not write the storey PNGs");

  return [model, o]() {
    ProgressPrinter printer(o->quiet || o->json);
    Context ctx = printer.MakeContext();
    auto cached = LoadModel(*model, ctx);
    if (!cached.ok()) return Fail(std::string(cached.status().message()));

    const std::string out = o->out.empty()
                                ? (fs::path("covplan-out") / fs::path(model->model).stem()).string()
                                : o->out;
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
