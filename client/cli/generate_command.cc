// `covplan generate artificial|storeys --out FILE`: the synthetic buildings of
// core/model/building_generator.h as OBJ files.
#include <cstdio>
#include <memory>

#include "client/cli/commands.h"
#include "core/model/building_generator.h"

namespace covplan::cli {

Runner AddGenerateCommand(CLI::App& app) {
  struct Options {
    std::string kind;
    std::string out;
    StoreyBuildingOptions storeys;
  };
  auto o = std::make_shared<Options>();
  app.add_option("kind", o->kind, "artificial (the paper's ~183 m² test building) or storeys")
      ->required()
      ->check(CLI::IsMember({"artificial", "storeys"}));
  app.add_option("--out,-o", o->out, "output OBJ file")->required();
  app.add_option("--storeys", o->storeys.storeys, "storeys (storeys kind)")
      ->check(CLI::Range(1, 50));
  app.add_option("--width", o->storeys.width_m, "footprint along x, m (storeys kind)")
      ->check(CLI::Range(12.0, 500.0));
  app.add_option("--depth", o->storeys.depth_m, "footprint along y, m (storeys kind)")
      ->check(CLI::Range(8.0, 500.0));
  app.add_option("--max-riser", o->storeys.max_riser_m, "maximum stair riser, m (storeys kind)")
      ->check(CLI::Range(0.05, 0.5));
  return [o]() {
    const TriangleMesh mesh =
        o->kind == "artificial" ? GenerateArtificialBuilding() : GenerateStoreyBuilding(o->storeys);
    if (auto s = WriteObj(mesh, o->out); !s.ok()) return Fail(std::string(s.message()));
    std::printf("wrote %s: %zu triangles, %zu elements, %.1f m² of surface\n", o->out.c_str(),
                mesh.triangles.size(), mesh.element_names.size(), mesh.total_area());
    return 0;
  };
}

}  // namespace covplan::cli
