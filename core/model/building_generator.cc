#include "core/model/building_generator.h"

#include <cmath>
#include <cstdio>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/util/file_io.h"

namespace covplan {
namespace {

using Eigen::Vector3f;

class Builder {
 public:
  explicit Builder(TriangleMesh& mesh) : mesh_(mesh) {}

  uint32_t Element(const std::string& name) {
    mesh_.element_names.push_back(name);
    return static_cast<uint32_t>(mesh_.element_names.size() - 1);
  }

  // Closed box with outward (counter-clockwise seen from outside) winding.
  void Box(const std::string& name, double x0, double y0, double z0, double x1, double y1,
           double z1) {
    if (x1 <= x0 || y1 <= y0 || z1 <= z0) return;
    const uint32_t e = Element(name);
    const uint32_t b = static_cast<uint32_t>(mesh_.vertices.size());
    for (int i = 0; i < 8; ++i) {
      mesh_.vertices.emplace_back((i & 1) ? x1 : x0, (i & 2) ? y1 : y0, (i & 4) ? z1 : z0);
    }
    static constexpr uint32_t kQuads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                              {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& q : kQuads) Quad(e, b + q[0], b + q[1], b + q[2], b + q[3]);
  }

  // Closed wedge rising along +x from z0 at x0 to z1 at x1 (a ramp), bottom at z0.
  void RampX(const std::string& name, double x0, double x1, double y0, double y1, double z0,
             double z1) {
    const uint32_t e = Element(name);
    const uint32_t b = static_cast<uint32_t>(mesh_.vertices.size());
    mesh_.vertices.emplace_back(x0, y0, z0);  // 0
    mesh_.vertices.emplace_back(x1, y0, z0);  // 1
    mesh_.vertices.emplace_back(x1, y1, z0);  // 2
    mesh_.vertices.emplace_back(x0, y1, z0);  // 3
    mesh_.vertices.emplace_back(x1, y0, z1);  // 4
    mesh_.vertices.emplace_back(x1, y1, z1);  // 5
    Quad(e, b + 0, b + 3, b + 2, b + 1);      // bottom, facing down
    Quad(e, b + 0, b + 4, b + 5, b + 3);      // slope, facing up and -x
    Quad(e, b + 1, b + 2, b + 5, b + 4);      // end face at x1, facing +x
    Tri(e, b + 0, b + 1, b + 4);              // side y0, facing -y
    Tri(e, b + 3, b + 5, b + 2);              // side y1, facing +y
  }

  // A wall along x (from x0 to x1 at y0..y1) or along y, with door openings centred at the
  // given coordinates along the wall: opening 0.9 m wide, 2.1 m high, lintel above.
  void WallX(const std::string& name, double x0, double x1, double y0, double y1, double z0,
             double height, const std::vector<double>& doors) {
    double from = x0;
    int part = 0;
    for (double c : doors) {
      Box(absl::StrFormat("%s_%d", name, part++), from, y0, z0, c - kDoorHalf, y1, z0 + height);
      Box(absl::StrFormat("%s_lintel_%d", name, part), c - kDoorHalf, y0, z0 + kDoorHeight,
          c + kDoorHalf, y1, z0 + height);
      from = c + kDoorHalf;
    }
    Box(absl::StrFormat("%s_%d", name, part), from, y0, z0, x1, y1, z0 + height);
  }
  void WallY(const std::string& name, double y0, double y1, double x0, double x1, double z0,
             double height, const std::vector<double>& doors) {
    double from = y0;
    int part = 0;
    for (double c : doors) {
      Box(absl::StrFormat("%s_%d", name, part++), x0, from, z0, x1, c - kDoorHalf, z0 + height);
      Box(absl::StrFormat("%s_lintel_%d", name, part), x0, c - kDoorHalf, z0 + kDoorHeight, x1,
          c + kDoorHalf, z0 + height);
      from = c + kDoorHalf;
    }
    Box(absl::StrFormat("%s_%d", name, part), x0, from, z0, x1, y1, z0 + height);
  }

  static constexpr double kDoorHalf = 0.45;
  static constexpr double kDoorHeight = 2.1;

 private:
  void Tri(uint32_t e, uint32_t a, uint32_t b, uint32_t c) {
    mesh_.triangles.push_back({a, b, c});
    mesh_.triangle_element.push_back(e);
  }
  void Quad(uint32_t e, uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
    Tri(e, a, b, c);
    Tri(e, a, c, d);
  }
  TriangleMesh& mesh_;
};

}  // namespace

TriangleMesh GenerateArtificialBuilding() {
  TriangleMesh mesh;
  Builder b(mesh);
  constexpr double kW = 16.0, kD = 11.5, kT = 0.2, kH = 2.8;
  b.Box("floor_slab", 0, 0, -0.2, kW, kD, 0);
  // Exterior walls.
  b.WallX("wall_south", 0, kW, 0, kT, 0, kH, {});
  b.WallX("wall_north", 0, kW, kD - kT, kD, 0, kH, {});
  b.WallY("wall_west", kT, kD - kT, 0, kT, 0, kH, {});
  b.WallY("wall_east", kT, kD - kT, kW - kT, kW, 0, kH, {});
  // Interior walls with doors: west rooms | hall + raised part | north-east rooms.
  b.WallY("wall_w1", kT, kD - kT, 5.9, 6.1, 0, kH, {3.0, 8.8});
  b.WallX("wall_w2", kT, 5.9, 5.9, 6.1, 0, kH, {3.0});
  b.WallX("wall_w3", 6.1, kW - kT, 5.9, 6.1, 0, kH, {7.5, 10.5});
  // The room with no door (unreachable): x 12.1..15.8, y 8.6..11.3.
  b.WallY("wall_closed_west", 8.4, kD - kT, 11.9, 12.1, 0, kH, {});
  b.WallX("wall_closed_south", 12.1, kW - kT, 8.4, 8.6, 0, kH, {});
  // A freestanding interior wall in the north-west room.
  b.WallY("wall_partition", 7.5, 10.0, 2.9, 3.1, 0, kH, {});
  // Raised part of the hall and the ramp up to it (0.5 m over 3.5 m: 8.1 degrees).
  b.Box("platform", 12.0, kT, 0, kW - kT, 5.9, 0.5);
  b.RampX("ramp", 8.5, 12.0, kT, 2.2, 0, 0.5);
  return mesh;
}

double StairRiserM(const StoreyBuildingOptions& o) {
  const int risers = static_cast<int>(std::ceil(o.storey_height_m / o.max_riser_m - 1e-9));
  return o.storey_height_m / risers;
}

TriangleMesh GenerateStoreyBuilding(const StoreyBuildingOptions& o) {
  TriangleMesh mesh;
  Builder b(mesh);
  const double W = o.width_m, D = o.depth_m, T = 0.2, S = o.slab_thickness_m;
  const double wall_h = o.storey_height_m - S;
  const int risers = static_cast<int>(std::ceil(o.storey_height_m / o.max_riser_m - 1e-9));
  const double riser = o.storey_height_m / risers;
  const double run = (risers - 1) * o.tread_m;
  const double stair_x0 = 3.0, stair_x1 = stair_x0 + run;
  // Corridor y in [cy - 2, cy + 2]; stairs use its south strip on even storeys and its north
  // strip on odd ones, so the middle 1.6 m always stays a walkable floor.
  const double cy = D / 2.0;
  const double south[2] = {cy - 2.0, cy - 0.8}, north[2] = {cy + 0.8, cy + 2.0};

  for (int k = 0; k <= o.storeys; ++k) {
    const double z = k * o.storey_height_m;
    const std::string slab = k == o.storeys ? "roof" : absl::StrFormat("slab_%d", k);
    // Slab k (k > 0) has the opening above stair k - 1.
    if (k == 0) {
      b.Box(slab, 0, 0, z - S, W, D, z);
    } else {
      const double* hole = ((k - 1) % 2 == 0) ? south : north;
      b.Box(slab + "_a", 0, 0, z - S, W, hole[0], z);
      b.Box(slab + "_b", 0, hole[1], z - S, W, D, z);
      b.Box(slab + "_c", 0, hole[0], z - S, stair_x0, hole[1], z);
      b.Box(slab + "_d", stair_x1, hole[0], z - S, W, hole[1], z);
    }
    if (k == o.storeys) break;

    const std::string s = absl::StrFormat("_%d", k);
    b.WallX("wall_south" + s, 0, W, 0, T, z, wall_h, {});
    b.WallX("wall_north" + s, 0, W, D - T, D, z, wall_h, {});
    b.WallY("wall_west" + s, T, D - T, 0, T, z, wall_h, {});
    b.WallY("wall_east" + s, T, D - T, W - T, W, z, wall_h, {});
    // Room doors on both corridor walls, one per room, none where the stairs are.
    std::vector<double> doors;
    std::vector<double> partitions;
    for (double x = T; x + o.room_width_m <= W - T + 1e-9; x += o.room_width_m) {
      const double door = x + o.room_width_m / 2.0;
      if (door < stair_x0 - 1.0 || door > stair_x1 + 1.0) doors.push_back(door);
      if (x > T) partitions.push_back(x);
    }
    b.WallX("wall_corridor_s" + s, T, W - T, cy - 2.1, cy - 2.0, z, wall_h, doors);
    b.WallX("wall_corridor_n" + s, T, W - T, cy + 2.0, cy + 2.1, z, wall_h, doors);
    for (size_t i = 0; i < partitions.size(); ++i) {
      const double x = partitions[i];
      b.WallY(absl::StrFormat("wall_room_s%d%s", i, s), T, cy - 2.1, x - 0.1, x + 0.1, z, wall_h,
              {});
      b.WallY(absl::StrFormat("wall_room_n%d%s", i, s), cy + 2.1, D - T, x - 0.1, x + 0.1, z,
              wall_h, {});
    }
    // Straight stair flight up to storey k + 1.
    if (k + 1 < o.storeys) {
      const double* strip = (k % 2 == 0) ? south : north;
      for (int i = 1; i < risers; ++i) {
        b.Box(absl::StrFormat("stair_%d_step_%d", k, i), stair_x0 + (i - 1) * o.tread_m, strip[0],
              z, stair_x0 + i * o.tread_m, strip[1], z + i * riser);
      }
    }
  }
  return mesh;
}

absl::Status WriteObj(const TriangleMesh& mesh, const std::string& path) {
  std::vector<std::vector<uint32_t>> by_element(mesh.element_names.size());
  for (uint32_t t = 0; t < mesh.triangles.size(); ++t) {
    by_element[mesh.triangle_element[t]].push_back(t);
  }
  std::string out = "# covplan synthetic building (Z up, metres)\n";
  uint32_t next = 1;
  for (size_t e = 0; e < by_element.size(); ++e) {
    if (by_element[e].empty()) continue;
    absl::StrAppend(&out, "o ", mesh.element_names[e], "\n");
    std::vector<int64_t> local(mesh.vertices.size(), -1);
    std::string faces;
    for (uint32_t t : by_element[e]) {
      absl::StrAppend(&faces, "f");
      for (uint32_t v : mesh.triangles[t]) {
        if (local[v] < 0) {
          local[v] = next++;
          const auto& p = mesh.vertices[v];
          absl::StrAppendFormat(&out, "v %.4f %.4f %.4f\n", p.x(), p.y(), p.z());
        }
        absl::StrAppend(&faces, " ", local[v]);
      }
      absl::StrAppend(&faces, "\n");
    }
    absl::StrAppend(&out, faces);
  }
  return WriteFileAtomic(path, out);
}

}  // namespace covplan
