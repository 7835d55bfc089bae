#include "client/cli/model_flags.h"

#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "core/model/mesh_loader.h"
#include "core/model/profile_loader.h"
#include "core/model/sandboxed_conversion.h"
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

void SetVecFromDoubles(v1::Vec3* v, const std::vector<double>& d) {
  v->set_x(d[0]);
  v->set_y(d[1]);
  v->set_z(d[2]);
}

}  // namespace

std::vector<std::string> ExtractGlobalIds(const std::string& text) {
  // An IFC GlobalId is 22 characters of the base-64 alphabet 0-9 A-Z a-z _ $ (IFC's
  // IfcGloballyUniqueId); anything else separates them.
  auto in_alphabet = [](char c) {
    return absl::ascii_isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '$';
  };
  std::vector<std::string> ids;
  size_t i = 0;
  while (i < text.size()) {
    if (!in_alphabet(text[i])) {
      ++i;
      continue;
    }
    size_t j = i;
    while (j < text.size() && in_alphabet(text[j])) ++j;
    if (j - i == 22) ids.push_back(text.substr(i, 22));
    i = j;
  }
  return ids;
}

bool ParseDoubles(const std::string& text, size_t count, std::vector<double>& out) {
  out.clear();
  for (auto part : absl::StrSplit(text, ',')) {
    char* end = nullptr;
    const std::string s(part);
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || end == nullptr || *end != '\0' || !std::isfinite(v)) return false;
    out.push_back(v);
  }
  return out.size() == count;
}

std::shared_ptr<ModelFlags> AddModelFlags(flags::Command app, bool model_as_option) {
  auto o = std::make_shared<ModelFlags>();
  const std::string model_help = "building model: " + SupportedFormats();
  if (model_as_option) {
    app.Option("--model", o->model, model_help);
  } else {
    app.Option("model", o->model, model_help).Required();
  }
  app.Option("--target", o->target_file,
             "separate mesh of the surfaces to cover (default: the complete model)");
  app.Option("--target-elements", o->element_patterns,
             "cover only elements whose whole name matches this RE2 regex (repeatable)");
  app.Option("--target-storeys", o->storeys,
             "cover only these storeys: names (IFC: the IfcBuildingStorey, e.g. \"Level 2\") "
             "or indices as `convert` lists them")
      .Delimiter(',');
  app.Option("--target-class", o->ifc_classes,
             "IFC: cover only elements of these classes (IfcWall also takes "
             "IfcWallStandardCase; case does not matter)")
      .Delimiter(',');
  app.Option("--target-ids", o->target_ids_file,
             "IFC: cover only the elements whose GlobalIds this file lists (any text, CSV or "
             "JSON list; every 22-character IFC GlobalId in it counts)");
  app.Option("--doors", o->doors,
             "IFC: open (door leaves left out: the robot passes) or closed (as modelled)")
      .OneOf({"open", "closed"})
      .ShowDefault();
  app.Flag("--furniture-targets", o->furniture_targets,
           "IFC: furniture is a target too (by default an obstacle only)");
  app.Flag("--site-terrain", o->site_terrain,
           "IFC: keep IfcSite geometry (terrain) as ground and obstacle (an outside plan)");
  app.Option("--target-box", o->boxes,
             "cover only triangles inside xmin,ymin,zmin,xmax,ymax,zmax (repeatable)");
  app.Option("--robot", o->robot, "robot profile name (data/robots/) or JSON file").ShowDefault();
  app.Option("--cache", o->cache,
             "bundle cache folder (default: $COVPLAN_CACHE_DIR, $XDG_CACHE_HOME/covplan or "
             "~/.cache/covplan)");
  app.Option("--scale", o->scale,
             "scale factor applied first (0.001 for millimetres; default 1, and a model "
             "whose size suggests another unit is refused until --scale is given)");
  app.Option("--rotate", o->rotate, "rotation rx,ry,rz in degrees (R = Rz Ry Rx)");
  app.Option("--translate", o->translate, "translation x,y,z in metres, applied last");
  app.Option("--up-axis", o->up_axis,
             "up axis of the file: auto (y for glTF/GLB/DAE/FBX, z otherwise), z or y")
      .OneOf({"auto", "z", "y"})
      .ShowDefault();
  app.Option("--target-seed", o->target_seed, "seed of the target sampling").ShowDefault();
  app.Option("--octomap-resolution", o->octomap_m, "OctoMap voxel, m (paper: 0.075)");
  app.Option("--sdf-voxel", o->sdf_m, "distance field voxel, m (paper: 0.05)");
  app.Option("--target-leaf", o->leaf_m, "target voxel filter leaf, m (paper: 0.1)");
  app.Option("--target-density", o->density, "target samples per m² before the voxel filter");
  app.Option("--navmesh-cell", o->nav_cell_m, "navmesh cell size, m (default 0.05)");
  app.Option("--max-triangles", o->max_triangles,
             "refuse models with more triangles than this (0: no limit)");
  app.Option("--max-target-points", o->max_target_points,
             "refuse targets with more points than this (0: no limit)");
  app.Option("--params", o->params_file,
             "conversion parameters as a ConversionParams JSON file (the service uses this); "
             "replaces the robot, transform, target and resolution options");
  app.Flag("--double-sided-floors", o->double_sided,
           "also treat downward-wound horizontal faces as floors");
  return o;
}

absl::StatusOr<v1::ConversionParams> ToConversionParams(const ModelFlags& o) {
  v1::ConversionParams params;
  if (!o.params_file.empty()) {
    auto text = ReadFile(o.params_file);
    if (!text.ok()) return text.status();
    if (!google::protobuf::util::JsonStringToMessage(*text, &params).ok()) {
      return absl::InvalidArgumentError("--params " + o.params_file +
                                        " is not a ConversionParams JSON file");
    }
    if (auto s = ValidateRobotProfile(params.robot()); !s.ok()) return s;
    return params;
  }
  auto robot = LoadRobotProfile(o.robot);
  if (!robot.ok()) return robot.status();
  *params.mutable_robot() = *robot;
  auto* t = params.mutable_transform();
  t->set_scale(o.scale);
  std::vector<double> v;
  if (!o.rotate.empty()) {
    if (!ParseDoubles(o.rotate, 3, v)) {
      return absl::InvalidArgumentError("--rotate needs rx,ry,rz (degrees)");
    }
    SetVecFromDoubles(t->mutable_rotation_deg(), v);
  }
  if (!o.translate.empty()) {
    if (!ParseDoubles(o.translate, 3, v)) {
      return absl::InvalidArgumentError("--translate needs x,y,z (metres)");
    }
    SetVecFromDoubles(t->mutable_translation_m(), v);
  }
  t->set_up_axis(o.up_axis == "z"   ? v1::UP_AXIS_Z
                 : o.up_axis == "y" ? v1::UP_AXIS_Y
                                    : v1::UP_AXIS_AUTO);
  auto* sel = params.mutable_target();
  sel->set_target_file(o.target_file);
  for (const auto& p : o.element_patterns) sel->add_element_patterns(p);
  for (const auto& s : o.storeys) {
    int index = 0;
    if (absl::SimpleAtoi(s, &index)) {
      sel->add_storeys(index);
    } else {
      sel->add_storey_names(s);
    }
  }
  for (const auto& c : o.ifc_classes) sel->add_ifc_classes(c);
  if (!o.target_ids_file.empty()) {
    auto text = ReadFile(o.target_ids_file);
    if (!text.ok()) return text.status();
    for (const auto& id : ExtractGlobalIds(*text)) sel->add_global_ids(id);
    if (sel->global_ids().empty()) {
      return absl::InvalidArgumentError("--target-ids " + o.target_ids_file +
                                        " holds no IFC GlobalId (22 characters of 0-9, A-Z, "
                                        "a-z, _ and $)");
    }
  }
  params.set_doors(o.doors == "closed" ? v1::DOORS_CLOSED : v1::DOORS_OPEN);
  params.set_furniture_targets(o.furniture_targets);
  params.set_site_terrain(o.site_terrain);
  for (const auto& b : o.boxes) {
    if (!ParseDoubles(b, 6, v)) {
      return absl::InvalidArgumentError("--target-box needs xmin,ymin,zmin,xmax,ymax,zmax");
    }
    auto* box = sel->add_boxes();
    SetVecFromDoubles(box->mutable_min(), {v[0], v[1], v[2]});
    SetVecFromDoubles(box->mutable_max(), {v[3], v[4], v[5]});
  }
  for (double x : {o.scale, o.octomap_m, o.sdf_m, o.leaf_m, o.density, o.nav_cell_m}) {
    if (x < 0 || !std::isfinite(x)) {
      return absl::InvalidArgumentError(
          absl::StrFormat("sizes and densities must be finite and >= 0 (got %g)", x));
    }
  }
  params.set_seed(o.target_seed);
  params.set_octomap_resolution_m(o.octomap_m);
  params.set_sdf_voxel_m(o.sdf_m);
  params.set_target_leaf_m(o.leaf_m);
  params.set_target_samples_per_m2(o.density);
  params.set_navmesh_cell_m(o.nav_cell_m);
  params.set_double_sided_floors(o.double_sided);
  return params;
}

absl::StatusOr<CachedBundle> LoadModel(const ModelFlags& flags, Context& ctx) {
  auto params = ToConversionParams(flags);
  if (!params.ok()) return params.status();
  ConversionLimits limits;
  limits.max_triangles = flags.max_triangles;
  limits.max_target_points = flags.max_target_points;
  // The importers run in a child: a file one of them crashes on is an error, not a core dump.
  return LoadOrConvertInChild(flags.model, *params,
                              flags.cache.empty() ? DefaultCacheDir() : flags.cache, ctx, limits,
                              ChildLimits());
}

}  // namespace covplan::cli
