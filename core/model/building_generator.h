// Synthetic buildings for tests and benchmarks (deterministic: no randomness at all).
//
// GenerateArtificialBuilding: the paper's kind of test building (§IV, ~183 m²): a 16 × 11.5 m
// floor slab, 0.2 m thick walls 2.8 m high, rooms joined by door openings 0.9 m × 2.1 m, one
// room with no door (unreachable), a freestanding interior wall, and a raised part (0.5 m)
// reached only by a 3.5 m ramp (8.1°). No roof, like the paper's model.
//
// GenerateStoreyBuilding: N storeys of a corridor-and-rooms floor joined by straight stairs
// (risers <= max_riser_m), a roof slab on top; for scale benchmarks up to 10 storeys /
// 15,000 m² (e.g. 50 × 30 m per storey).
//
// Every part is a named element (slab_0, wall_..., door openings are gaps, stair_0_step_3,
// ramp, platform) so target selection by element name can be tested.
#ifndef COVPLAN_CORE_MODEL_BUILDING_GENERATOR_H_
#define COVPLAN_CORE_MODEL_BUILDING_GENERATOR_H_

#include <string>

#include "absl/status/status.h"
#include "core/model/triangle_mesh.h"

namespace covplan {

struct ArtificialBuildingInfo {
  // Points on the floor of some rooms, for tests (z = floor top).
  static constexpr double kHallPoint[3] = {8.0, 4.0, 0.0};
  static constexpr double kPlatformPoint[3] = {14.0, 3.0, 0.5};
  static constexpr double kClosedRoomPoint[3] = {14.0, 10.0, 0.0};
  static constexpr double kWestRoomPoint[3] = {2.0, 2.0, 0.0};
  static constexpr double kNorthWestRoomPoint[3] = {1.5, 9.0, 0.0};
};

TriangleMesh GenerateArtificialBuilding();

struct StoreyBuildingOptions {
  int storeys = 2;
  double width_m = 24.0;         // along x
  double depth_m = 14.0;         // along y
  double storey_height_m = 3.0;  // floor top to floor top
  double slab_thickness_m = 0.2;
  double max_riser_m = 0.18;
  double tread_m = 0.28;
  double room_width_m = 6.0;
};

// Storey k's floor top is at z = k * storey_height_m.
TriangleMesh GenerateStoreyBuilding(const StoreyBuildingOptions& options);

// The riser height GenerateStoreyBuilding uses for these options.
double StairRiserM(const StoreyBuildingOptions& options);

// Wavefront OBJ with one `o` object per element (assimp keeps the names as nodes).
absl::Status WriteObj(const TriangleMesh& mesh, const std::string& path);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_BUILDING_GENERATOR_H_
