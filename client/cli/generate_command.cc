// `covplan generate artificial|storeys --out FILE`: the synthetic buildings of
// core/model/building_generator.h as OBJ files.
#include <cstdio>
#include <memory>

#include "client/cli/commands.h"
#include "core/model/building_generator.h"

namespace covplan::cli {

Runner AddGenerateCommand(flags::Command app) {
  struct Options {
    std::string kind;
    std::string out;
    StoreyBuildingOptions storeys;
  };
  auto o = std::make_shared<Options>();
  app.Option("kind", o->kind, "artificial (the paper's ~183 m² test building) or storeys")
      .Required()
      .OneOf({"artificial", "storeys"});
  app.Option("--out,-o", o->out, "output OBJ file").Required();
  app.Option("--storeys", o->storeys.storeys, "storeys (storeys kind)").Range(1, 50);
  app.Option("--width", o->storeys.width_m, "footprint along x, m (storeys kind)")
      .Range(12.0, 500.0);
  app.Option("--depth", o->storeys.depth_m, "footprint along y, m (storeys kind)")
      .Range(8.0, 500.0);
  app.Option("--max-riser", o->storeys.max_riser_m, "maximum stair riser, m (storeys kind)")
      .Range(0.05, 0.5);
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
