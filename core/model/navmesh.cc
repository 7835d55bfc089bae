#include "core/model/navmesh.h"

#include <DetourNavMesh.h>
#include <DetourNavMeshQuery.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <deque>
#include <random>
#include <unordered_map>
#include <unordered_set>

#include "absl/strings/str_format.h"
#include "core/model/internal/detour_tile_check.h"
#include "core/util/byte_io.h"

namespace covplan {
namespace {
constexpr uint32_t kMagic = 0x564e5343;  // "CSNV"
constexpr uint32_t kVersion = 1;
// The detail mesh follows the floor to within its sample error (MakeRecastConfig's
// detailSampleMaxError), so a point on the floor may lie this much off the polygon's surface.
constexpr double kSnapHeightSlackM = 0.05;

unsigned NextPow2(unsigned v) {
  unsigned p = 1;
  while (p < v) p <<= 1;
  return p;
}
}  // namespace

NavMesh::~NavMesh() {
  view_query_.reset();
  if (owns_mesh_) dtFreeNavMesh(mesh_);
}

std::unique_ptr<NavMesh> NavMesh::Over(const NavAgent& agent, dtNavMesh* mesh) {
  std::unique_ptr<NavMesh> nav(new NavMesh());
  nav->agent_ = agent;
  nav->mesh_ = mesh;
  nav->owns_mesh_ = false;
  return nav;
}

absl::StatusOr<std::unique_ptr<NavMesh>> NavMesh::FromTiles(const NavAgent& agent,
                                                            const float origin_rc[3],
                                                            float tile_width_m,
                                                            std::vector<std::string> tiles) {
  std::unique_ptr<NavMesh> nav(new NavMesh());
  nav->agent_ = agent;
  std::copy(origin_rc, origin_rc + 3, nav->origin_rc_);
  nav->tile_width_m_ = tile_width_m;
  nav->tiles_ = std::move(tiles);
  nav->mesh_ = dtAllocNavMesh();
  // Detour packs salt, tile and polygon into a 32-bit reference: 22 bits for tile + polygon.
  const unsigned tile_bits = std::max(
      1u, static_cast<unsigned>(std::log2(NextPow2(std::max<size_t>(1, nav->tiles_.size())))));
  if (tile_bits > 14) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "the navmesh needs %d tiles, more than Detour's 32-bit references allow; use a larger "
        "navmesh cell size",
        nav->tiles_.size()));
  }
  dtNavMeshParams params{};
  std::copy(origin_rc, origin_rc + 3, params.orig);
  params.tileWidth = tile_width_m;
  params.tileHeight = tile_width_m;
  params.maxTiles = 1 << tile_bits;
  params.maxPolys = 1 << (22 - tile_bits);
  if (dtStatusFailed(nav->mesh_->init(&params))) {
    return absl::InternalError("Detour could not initialise the navmesh");
  }
  for (auto& tile : nav->tiles_) {
    if (auto s = internal::CheckDetourTile(tile); !s.ok()) return s;
    if (dtStatusFailed(nav->mesh_->addTile(reinterpret_cast<unsigned char*>(tile.data()),
                                           static_cast<int>(tile.size()), 0, 0, nullptr))) {
      return absl::DataLossError("a navmesh tile is corrupt or does not fit the mesh");
    }
  }
  return nav;
}

absl::StatusOr<NavPoint> NavMesh::Snap(const Eigen::Vector3f& p, double tolerance_m) const {
  dtNavMeshQuery query;
  if (dtStatusFailed(query.init(mesh_, 64))) return absl::InternalError("navmesh query init");
  dtQueryFilter filter;
  const Eigen::Vector3f rc = ToRecast(p);
  double tol = tolerance_m;
  for (;;) {
    const float extents[3] = {static_cast<float>(tol), static_cast<float>(tol),
                              static_cast<float>(tol)};
    dtPolyRef ref = 0;
    float nearest[3] = {0, 0, 0};
    query.findNearestPoly(rc.data(), extents, &filter, &ref, nearest);
    // Detour returns any polygon whose bounds overlap the query box, so the nearest point of a
    // sloped stair polygon can lie far above or below the box: not within the tolerance.
    const Eigen::Vector3f q = FromRecast(nearest);
    const Eigen::Vector3f off = (q - p).cwiseAbs();
    const bool in_box =
        off.x() <= tol + 1e-3 && off.y() <= tol + 1e-3 && off.z() <= tol + kSnapHeightSlackM;
    if (ref != 0 && (in_box || tol != tolerance_m)) {
      const double distance = (q - p).norm();
      if (tol == tolerance_m || distance <= tolerance_m) return NavPoint{ref, q};
      return absl::NotFoundError(absl::StrFormat(
          "point (%.2f, %.2f, %.2f) is %.1f m from any traversable floor (tolerance %.2f m); "
          "the nearest is (%.2f, %.2f, %.2f)",
          p.x(), p.y(), p.z(), distance, tolerance_m, q.x(), q.y(), q.z()));
    }
    if (tol > 100.0 || polygon_count() == 0) break;
    tol = std::max(2 * tol, 1.0);
  }
  return absl::NotFoundError(
      absl::StrFormat("point (%.2f, %.2f, %.2f) is more than 100 m from any traversable floor",
                      p.x(), p.y(), p.z()));
}

std::vector<uint64_t> NavMesh::ReachableFrom(uint64_t start) const {
  std::vector<uint64_t> out;
  if (start == 0 || !mesh_->isValidPolyRef(static_cast<dtPolyRef>(start))) return out;
  std::unordered_set<dtPolyRef> seen{static_cast<dtPolyRef>(start)};
  std::deque<dtPolyRef> queue{static_cast<dtPolyRef>(start)};
  while (!queue.empty()) {
    const dtPolyRef ref = queue.front();
    queue.pop_front();
    out.push_back(ref);
    const dtMeshTile* tile = nullptr;
    const dtPoly* poly = nullptr;
    static_cast<const dtNavMesh*>(mesh_)->getTileAndPolyByRefUnsafe(ref, &tile, &poly);
    for (unsigned i = poly->firstLink; i != DT_NULL_LINK; i = tile->links[i].next) {
      const dtPolyRef next = tile->links[i].ref;
      if (next != 0 && seen.insert(next).second) queue.push_back(next);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

bool NavMesh::Connected(uint64_t a, uint64_t b) const {
  const auto reach = ReachableFrom(a);
  return std::binary_search(reach.begin(), reach.end(), b);
}

std::vector<NavPolygon> NavMesh::Polygons() const {
  std::vector<NavPolygon> out;
  const dtNavMesh* m = mesh_;
  for (int t = 0; t < m->getMaxTiles(); ++t) {
    const dtMeshTile* tile = m->getTile(t);
    if (tile == nullptr || tile->header == nullptr) continue;
    const dtPolyRef base = m->getPolyRefBase(tile);
    for (int i = 0; i < tile->header->polyCount; ++i) {
      const dtPoly& poly = tile->polys[i];
      if (poly.getType() != DT_POLYTYPE_GROUND) continue;
      NavPolygon np;
      np.ref = base | static_cast<dtPolyRef>(i);
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      for (int v = 0; v < poly.vertCount; ++v) {
        np.vertices.push_back(FromRecast(&tile->verts[poly.verts[v] * 3]));
        sum += np.vertices.back();
      }
      double twice = 0.0;  // shoelace formula on the x-y projection
      for (size_t v = 0; v < np.vertices.size(); ++v) {
        const auto& a = np.vertices[v];
        const auto& b = np.vertices[(v + 1) % np.vertices.size()];
        twice += static_cast<double>(a.x()) * b.y() - static_cast<double>(b.x()) * a.y();
      }
      np.area_m2 = 0.5 * std::abs(twice);
      np.centroid = sum / static_cast<float>(std::max<size_t>(1, np.vertices.size()));
      out.push_back(std::move(np));
    }
  }
  return out;
}

namespace {

struct FanTriangle {
  uint64_t polygon;
  Eigen::Vector3f a, b, c;
};

std::vector<FanTriangle> Fans(const dtNavMesh& m, const std::vector<uint64_t>& polygons) {
  std::vector<FanTriangle> fans;
  for (uint64_t ref : polygons) {
    const dtMeshTile* tile = nullptr;
    const dtPoly* poly = nullptr;
    if (dtStatusFailed(m.getTileAndPolyByRef(static_cast<dtPolyRef>(ref), &tile, &poly))) continue;
    if (poly->getType() != DT_POLYTYPE_GROUND) continue;
    const Eigen::Vector3f a = FromRecast(&tile->verts[poly->verts[0] * 3]);
    for (int v = 1; v + 1 < poly->vertCount; ++v) {
      fans.push_back({ref, a, FromRecast(&tile->verts[poly->verts[v] * 3]),
                      FromRecast(&tile->verts[poly->verts[v + 1] * 3])});
    }
  }
  return fans;
}

double FanArea(const FanTriangle& t) { return 0.5 * (t.b - t.a).cross(t.c - t.a).norm(); }

}  // namespace

double NavMesh::Area(const std::vector<uint64_t>& polygons) const {
  double area = 0;
  for (const auto& t : Fans(*mesh_, polygons)) area += FanArea(t);
  return area;
}

std::vector<NavPoint> NavMesh::SampleByArea(const std::vector<uint64_t>& polygons, size_t count,
                                            uint64_t seed) const {
  const std::vector<FanTriangle> fans = Fans(*mesh_, polygons);
  std::vector<double> cumulative;
  double total = 0;
  for (const auto& t : fans) cumulative.push_back(total += FanArea(t));
  std::vector<NavPoint> out;
  if (fans.empty() || total <= 0) return out;
  dtNavMeshQuery query;
  query.init(mesh_, 64);
  std::mt19937_64 rng(seed);
  auto uniform = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  out.reserve(count);
  for (size_t i = 0; i < count; ++i) {
    const size_t k = std::min<size_t>(
        fans.size() - 1, std::upper_bound(cumulative.begin(), cumulative.end(), uniform() * total) -
                             cumulative.begin());
    const FanTriangle& t = fans[k];
    const double r1 = std::sqrt(uniform()), r2 = uniform();
    Eigen::Vector3f p = ((1 - r1) * t.a.cast<double>() + r1 * (1 - r2) * t.b.cast<double>() +
                         r1 * r2 * t.c.cast<double>())
                            .cast<float>();
    float height = 0;
    const Eigen::Vector3f rc = ToRecast(p);
    if (dtStatusSucceed(
            query.getPolyHeight(static_cast<dtPolyRef>(t.polygon), rc.data(), &height))) {
      p.z() = height;
    }
    out.push_back({t.polygon, p});
  }
  return out;
}

NavGraph NavMesh::Graph(const std::vector<NavPoint>& points) const {
  NavGraph g;
  const dtNavMesh& m = *mesh_;
  // Nodes keyed by position (1 mm grid) so shared vertices and portals merge.
  std::unordered_map<uint64_t, uint32_t> by_position;
  auto node = [&](const Eigen::Vector3f& p) {
    const auto q = (p * 1000.0f).array().round().cast<int64_t>();
    const uint64_t key = (static_cast<uint64_t>(q.x() & 0x1FFFFF)) |
                         (static_cast<uint64_t>(q.y() & 0x1FFFFF) << 21) |
                         (static_cast<uint64_t>(q.z() & 0x1FFFFF) << 42);
    auto [it, inserted] = by_position.emplace(key, static_cast<uint32_t>(g.nodes.size()));
    if (inserted) g.nodes.push_back(p);
    return it->second;
  };
  std::unordered_map<dtPolyRef, std::vector<uint32_t>> members;
  for (int t = 0; t < m.getMaxTiles(); ++t) {
    const dtMeshTile* tile = m.getTile(t);
    if (tile == nullptr || tile->header == nullptr) continue;
    const dtPolyRef base = m.getPolyRefBase(tile);
    for (int i = 0; i < tile->header->polyCount; ++i) {
      const dtPoly& poly = tile->polys[i];
      if (poly.getType() != DT_POLYTYPE_GROUND) continue;
      const dtPolyRef ref = base | static_cast<dtPolyRef>(i);
      auto& list = members[ref];
      for (int v = 0; v < poly.vertCount; ++v) {
        list.push_back(node(FromRecast(&tile->verts[poly.verts[v] * 3])));
      }
      for (unsigned l = poly.firstLink; l != DT_NULL_LINK; l = tile->links[l].next) {
        const dtLink& link = tile->links[l];
        const Eigen::Vector3f va = FromRecast(&tile->verts[poly.verts[link.edge] * 3]);
        const Eigen::Vector3f vb =
            FromRecast(&tile->verts[poly.verts[(link.edge + 1) % poly.vertCount] * 3]);
        Eigen::Vector3f left = va, right = vb;
        if (link.side != 0xff) {  // a portal on a tile border covers part of the edge
          left = va + (vb - va) * (link.bmin / 255.0f);
          right = va + (vb - va) * (link.bmax / 255.0f);
        }
        for (const Eigen::Vector3f& p : {left, right, Eigen::Vector3f(0.5f * (left + right))}) {
          const uint32_t id = node(p);
          list.push_back(id);
          members[link.ref].push_back(id);
        }
      }
    }
  }
  g.point_base = g.nodes.size();
  for (size_t i = 0; i < points.size(); ++i) {
    g.nodes.push_back(points[i].position);
    members[static_cast<dtPolyRef>(points[i].polygon)].push_back(
        static_cast<uint32_t>(g.point_base + i));
  }
  // Cliques per polygon into an edge list, then CSR.
  std::vector<std::vector<std::pair<uint32_t, float>>> adj(g.nodes.size());
  for (auto& [ref, list] : members) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
    for (size_t a = 0; a < list.size(); ++a) {
      for (size_t b = a + 1; b < list.size(); ++b) {
        const float w = (g.nodes[list[a]] - g.nodes[list[b]]).norm();
        adj[list[a]].push_back({list[b], w});
        adj[list[b]].push_back({list[a], w});
      }
    }
  }
  g.adjacency_start.assign(g.nodes.size() + 1, 0);
  for (size_t v = 0; v < adj.size(); ++v) {
    std::sort(adj[v].begin(), adj[v].end());
    adj[v].erase(std::unique(adj[v].begin(), adj[v].end(),
                             [](const auto& x, const auto& y) { return x.first == y.first; }),
                 adj[v].end());
    g.adjacency_start[v + 1] = g.adjacency_start[v] + static_cast<uint32_t>(adj[v].size());
    for (const auto& [to, w] : adj[v]) {
      g.adjacency.push_back(to);
      g.weight_m.push_back(w);
    }
  }
  return g;
}

absl::StatusOr<std::vector<Eigen::Vector3f>> NavMesh::StraightPath(const NavPoint& a,
                                                                   const NavPoint& b) const {
  constexpr int kMaxPolys = 8192;
  // A* keeps a search node per polygon and side it enters by (DT_MAX_STATES_PER_NODE, 4): four
  // per polygon never run out below Detour's 65,535, and a session's view (re-made when
  // obstacles add polygons) stays small.
  const int nodes = static_cast<int>(std::clamp<size_t>(4 * polygon_count() + 64, 256, 65535));
  dtNavMeshQuery own;
  dtNavMeshQuery* q = &own;
  if (!owns_mesh_) {
    if (!view_query_ || view_query_nodes_ < nodes) {
      view_query_ = std::make_unique<dtNavMeshQuery>();
      view_query_nodes_ = nodes;
      if (dtStatusFailed(view_query_->init(mesh_, nodes))) {
        view_query_.reset();
        return absl::InternalError("navmesh query init");
      }
    }
    q = view_query_.get();
  } else if (dtStatusFailed(own.init(mesh_, nodes))) {
    return absl::InternalError("navmesh query init");
  }
  dtNavMeshQuery& query = *q;
  dtQueryFilter filter;
  const Eigen::Vector3f ra = ToRecast(a.position), rb = ToRecast(b.position);
  std::vector<dtPolyRef> corridor(kMaxPolys);
  int count = 0;
  const dtStatus status =
      query.findPath(static_cast<dtPolyRef>(a.polygon), static_cast<dtPolyRef>(b.polygon),
                     ra.data(), rb.data(), &filter, corridor.data(), &count, kMaxPolys);
  if (dtStatusFailed(status) || count == 0 || corridor[count - 1] != b.polygon ||
      (status & DT_PARTIAL_RESULT)) {
    return absl::NotFoundError(absl::StrFormat(
        "no path on the navmesh from (%.2f, %.2f, %.2f) to (%.2f, %.2f, %.2f)", a.position.x(),
        a.position.y(), a.position.z(), b.position.x(), b.position.y(), b.position.z()));
  }
  std::vector<float> straight(3 * kMaxPolys);
  int points = 0;
  if (dtStatusFailed(query.findStraightPath(ra.data(), rb.data(), corridor.data(), count,
                                            straight.data(), nullptr, nullptr, &points,
                                            kMaxPolys))) {
    return absl::InternalError("detour: straight path failed");
  }
  std::vector<Eigen::Vector3f> out;
  for (int i = 0; i < points; ++i) out.push_back(FromRecast(&straight[3 * i]));
  return out;
}

size_t NavMesh::polygon_count() const {
  size_t n = 0;
  const dtNavMesh* m = mesh_;
  for (int t = 0; t < m->getMaxTiles(); ++t) {
    const dtMeshTile* tile = m->getTile(t);
    if (tile != nullptr && tile->header != nullptr) n += tile->header->polyCount;
  }
  return n;
}

std::string NavMesh::Serialize() const {
  ByteWriter w;
  w.Put(kMagic);
  w.Put(kVersion);
  w.Put(agent_);
  w.Put(origin_rc_);
  w.Put(tile_width_m_);
  w.Put<uint64_t>(tiles_.size());
  for (const auto& t : tiles_) w.PutString(t);
  return std::move(w.bytes());
}

absl::StatusOr<std::unique_ptr<NavMesh>> NavMesh::Deserialize(const std::string& bytes) {
  ByteReader r(bytes);
  uint32_t magic = 0, version = 0;
  NavAgent agent;
  float origin[3];
  float width = 0;
  uint64_t count = 0;
  if (!r.Get(magic) || magic != kMagic || !r.Get(version) || version != kVersion) {
    return absl::DataLossError("not a covplan navmesh (bad magic or version)");
  }
  if (!r.Get(agent) || !r.Get(origin) || !r.Get(width) || !r.Get(count) || count > (1u << 14)) {
    return absl::DataLossError("navmesh file is truncated");
  }
  std::vector<std::string> tiles(count);
  for (auto& t : tiles) {
    if (!r.GetString(t)) return absl::DataLossError("navmesh file is truncated");
  }
  if (!r.AtEnd()) return absl::DataLossError("navmesh file has trailing bytes");
  return FromTiles(agent, origin, width, std::move(tiles));
}

}  // namespace covplan
