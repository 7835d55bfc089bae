#include "core/route/path_costs.h"

#include <queue>

#include "core/util/parallel_for.h"
#include "core/util/stages.h"

namespace covplan {

PathCosts ComputePathCosts(const NavMesh& navmesh, const std::vector<NavPoint>& points,
                           Context& ctx, std::string_view stage) {
  const NavGraph g = navmesh.Graph(points);
  const size_t n = points.size();
  PathCosts out;
  out.costs = CostMatrix(n);
  ctx.Progress(stage, 0.1);
  ParallelFor(size_t{0}, n, [&](size_t s) {
    if (ctx.cancelled()) return;  // the caller checks once all sources are done
    std::vector<double> dist(g.nodes.size(), kInfinity);
    using Item = std::pair<double, uint32_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
    const auto source = static_cast<uint32_t>(g.point_base + s);
    dist[source] = 0;
    heap.push({0.0, source});
    size_t settled_points = 0;
    while (!heap.empty() && settled_points < n) {
      const auto [d, v] = heap.top();
      heap.pop();
      if (d > dist[v]) continue;
      if (v >= g.point_base) ++settled_points;  // stop once every point is final
      for (uint32_t e = g.adjacency_start[v]; e < g.adjacency_start[v + 1]; ++e) {
        const uint32_t to = g.adjacency[e];
        const double nd = d + g.weight_m[e];
        if (nd < dist[to]) {
          dist[to] = nd;
          heap.push({nd, to});
        }
      }
    }
    for (size_t t = 0; t < n; ++t) out.costs.at(s, t) = dist[g.point_base + t];
  });
  // Dijkstra from each end gives the same length up to rounding; keep the matrix symmetric.
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      const double v = std::min(out.costs(i, j), out.costs(j, i));
      out.costs.at(i, j) = out.costs.at(j, i) = v;
      if (!std::isfinite(v)) out.unreachable.emplace_back(i, j);
    }
  }
  return out;
}

}  // namespace covplan
