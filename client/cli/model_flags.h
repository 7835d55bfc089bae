// The options that say which model to plan on and how to convert it, shared by every
// subcommand that needs a ModelBundle (convert, viewpoints, later plan).
#ifndef COVPLAN_CLIENT_CLI_MODEL_FLAGS_H_
#define COVPLAN_CLIENT_CLI_MODEL_FLAGS_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/flags/flags.h"
#include "core/model/bundle_store.h"

namespace covplan::cli {

struct ModelFlags {
  std::string model, target_file, robot = "spot", cache, up_axis = "auto", params_file;
  std::vector<std::string> element_patterns, boxes, storeys, ifc_classes;
  std::string target_ids_file, doors = "open";
  bool furniture_targets = false, site_terrain = false;
  std::string rotate, translate;
  double scale = 0.0;  // 0: 1, and the model's size is checked for a likely wrong unit
  uint64_t target_seed = 0;
  double octomap_m = 0, sdf_m = 0, leaf_m = 0, density = 0, nav_cell_m = 0;
  bool double_sided = false;
  uint64_t max_triangles = 0, max_target_points = 0;
};

// The model is a required positional argument, or with model_as_option an optional --model.
std::shared_ptr<ModelFlags> AddModelFlags(flags::Command app, bool model_as_option = false);
absl::StatusOr<v1::ConversionParams> ToConversionParams(const ModelFlags& flags);
// Loads the model's bundle from the cache, converting it first when needed, in a child process
// (core/model/sandboxed_conversion.h): call it before the command starts threads.
absl::StatusOr<CachedBundle> LoadModel(const ModelFlags& flags, Context& ctx);

// The IFC GlobalIds in a text (a list, CSV or JSON a BIM platform's selection exports): every run
// of exactly 22 characters of IFC's GlobalId alphabet, in order.
std::vector<std::string> ExtractGlobalIds(const std::string& text);

// "x,y,z" (count numbers separated by commas).
bool ParseDoubles(const std::string& text, size_t count, std::vector<double>& out);

}  // namespace covplan::cli

#endif  // COVPLAN_CLIENT_CLI_MODEL_FLAGS_H_
