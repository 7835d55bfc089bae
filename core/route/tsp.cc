#include "core/route/tsp.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "absl/strings/str_format.h"
#include "core/util/parallel_for.h"

namespace covplan {
namespace {

using Path = std::vector<uint32_t>;

// 53 random bits to [0, 1); std distributions are implementation-defined.
bool Cancelled(const TspOptions& o) {
  return o.cancel != nullptr && o.cancel->load(std::memory_order_relaxed);
}

double Uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
size_t Below(std::mt19937_64& rng, size_t n) { return static_cast<size_t>(Uniform(rng) * n); }

// The working problem: infinite costs replaced by a penalty larger than any finite path, so
// the searches stay arithmetic and a path through an unreachable pair always loses.
struct Problem {
  size_t n;
  bool closed;
  std::vector<double> c;
  double operator()(int i, int j) const { return j < 0 ? 0.0 : c[i * n + j]; }
};

Problem MakeProblem(const CostMatrix& m, bool closed) {
  Problem p{m.size(), closed, std::vector<double>(m.size() * m.size())};
  double finite_sum = 0;
  for (size_t i = 0; i < p.n; ++i) {
    for (size_t j = 0; j < p.n; ++j) {
      if (std::isfinite(m(i, j))) finite_sum += m(i, j);
    }
  }
  const double penalty = 10.0 * finite_sum + 1e6;
  for (size_t i = 0; i < p.n; ++i) {
    for (size_t j = 0; j < p.n; ++j) p.c[i * p.n + j] = std::isfinite(m(i, j)) ? m(i, j) : penalty;
  }
  return p;
}

double Cost(const Problem& c, const Path& p) {
  double sum = 0;
  for (size_t i = 0; i + 1 < p.size(); ++i) sum += c(p[i], p[i + 1]);
  if (c.closed && p.size() > 1) sum += c(p.back(), p[0]);
  return sum;
}

Path NearestNeighbour(const Problem& c) {
  Path p{0};
  std::vector<char> used(c.n, 0);
  used[0] = 1;
  for (size_t k = 1; k < c.n; ++k) {
    int best = -1;
    for (size_t j = 0; j < c.n; ++j) {
      if (!used[j] && (best < 0 || c(p.back(), j) < c(p.back(), best))) best = static_cast<int>(j);
    }
    used[best] = 1;
    p.push_back(static_cast<uint32_t>(best));
  }
  return p;
}

// 2-opt and Or-opt over neighbour lists until no improving move is left.
class LocalSearch {
 public:
  LocalSearch(const Problem& c, int k) : c_(c), neighbours_(c.n) {
    for (size_t a = 0; a < c.n; ++a) {
      std::vector<uint32_t> others;
      for (size_t b = 0; b < c.n; ++b) {
        if (b != a) others.push_back(static_cast<uint32_t>(b));
      }
      const size_t keep = std::min<size_t>(k, others.size());
      std::partial_sort(others.begin(), others.begin() + keep, others.end(),
                        [&](uint32_t x, uint32_t y) { return c(a, x) < c(a, y); });
      others.resize(keep);
      neighbours_[a] = std::move(others);
    }
  }

  void Run(Path& p) const {
    const int n = static_cast<int>(p.size());
    if (n < 3) return;
    std::vector<int> pos(c_.n);
    auto index = [&] {
      for (int i = 0; i < n; ++i) pos[p[i]] = i;
    };
    auto nxt = [&](int i) {
      return i + 1 < n ? static_cast<int>(p[i + 1]) : (c_.closed ? static_cast<int>(p[0]) : -1);
    };
    index();
    bool improved = true;
    while (improved) {
      improved = false;
      // 2-opt: reverse p[i..j] (1 <= i <= j <= n - 1), which replaces the edges
      // (p[i-1], p[i]) and (p[j], p[j+1]) by (p[i-1], p[j]) and (p[i], p[j+1]). For each node a
      // and each near neighbour b, try the four reversals that make a and b adjacent.
      for (int ia = 0; ia < n && !improved; ++ia) {
        for (uint32_t b : neighbours_[p[ia]]) {
          const int ib = pos[b];
          const int moves[4][2] = {{ia + 1, ib}, {ib + 1, ia}, {ia, ib - 1}, {ib, ia - 1}};
          for (const auto& m : moves) {
            const int i = m[0], j = m[1];
            if (i < 1 || i >= j || j >= n) continue;
            const double delta =
                c_(p[i - 1], p[j]) + c_(p[i], nxt(j)) - c_(p[i - 1], p[i]) - c_(p[j], nxt(j));
            if (delta < -1e-9) {
              std::reverse(p.begin() + i, p.begin() + j + 1);
              index();
              improved = true;
              break;
            }
          }
          if (improved) break;
        }
      }
      if (improved) continue;
      // Or-opt: move p[s..e] (1 to 3 nodes) after position k, possibly reversed.
      for (int s = 1; s < n && !improved; ++s) {
        for (int len = 1; len <= 3 && !improved; ++len) {
          const int e = s + len - 1;
          if (e >= n) break;
          const double removed = c_(p[s - 1], p[s]) + c_(p[e], nxt(e)) - c_(p[s - 1], nxt(e));
          for (uint32_t end_node : {p[s], p[e]}) {
            for (uint32_t b : neighbours_[end_node]) {
              for (int k : {pos[b], pos[b] - 1}) {
                if (k < 0 || (k >= s - 1 && k <= e)) continue;
                const int after = nxt(k);
                const double base = c_(p[k], after);
                const double forward = c_(p[k], p[s]) + c_(p[e], after) - base;
                const double reversed = c_(p[k], p[e]) + c_(p[s], after) - base;
                const bool rev = reversed < forward;
                if (std::min(forward, reversed) - removed < -1e-9) {
                  Path seg(p.begin() + s, p.begin() + e + 1);
                  if (rev) std::reverse(seg.begin(), seg.end());
                  Path rest;
                  rest.reserve(n);
                  for (int i = 0; i < n; ++i) {
                    if (i >= s && i <= e) continue;
                    rest.push_back(p[i]);
                    if (i == k) rest.insert(rest.end(), seg.begin(), seg.end());
                  }
                  p = std::move(rest);
                  index();
                  improved = true;
                  break;
                }
              }
              if (improved) break;
            }
            if (improved) break;
          }
        }
      }
    }
  }

 private:
  const Problem& c_;
  std::vector<std::vector<uint32_t>> neighbours_;
};

// A B C D -> A C B D with A holding the start. The last segment D may be empty (cut at n), so
// a kick can also change where an open path ends.
Path DoubleBridge(const Path& p, std::mt19937_64& rng) {
  const size_t n = p.size();
  if (n < 4) return p;
  size_t cut[3];
  do {
    for (auto& x : cut) x = 1 + Below(rng, n);
    std::sort(cut, cut + 3);
  } while (cut[0] == cut[1] || cut[1] == cut[2]);
  Path q(p.begin(), p.begin() + cut[0]);
  q.insert(q.end(), p.begin() + cut[1], p.begin() + cut[2]);
  q.insert(q.end(), p.begin() + cut[0], p.begin() + cut[1]);
  q.insert(q.end(), p.begin() + cut[2], p.end());
  return q;
}

TspResult Ils(const Problem& c, const TspOptions& o) {
  const Path start = NearestNeighbour(c);
  const LocalSearch search(c, o.neighbours);
  const int restarts = std::max(1, o.restarts);
  std::vector<Path> best(restarts);
  std::vector<double> best_cost(restarts);
  ParallelFor(0, restarts, [&](int r) {
    std::mt19937_64 rng(o.seed + static_cast<uint64_t>(r));
    Path p = r == 0 ? start : DoubleBridge(start, rng);
    search.Run(p);
    double cost = Cost(c, p);
    for (int k = 0; k < o.kicks_per_restart && !Cancelled(o); ++k) {
      Path q = DoubleBridge(p, rng);
      search.Run(q);
      const double qc = Cost(c, q);
      if (qc < cost - 1e-12) {
        p = std::move(q);
        cost = qc;
      }
    }
    best[r] = std::move(p);
    best_cost[r] = cost;
  });
  const size_t r = std::min_element(best_cost.begin(), best_cost.end()) - best_cost.begin();
  return {best[r], best_cost[r], Cost(c, start)};
}

Path MstPreorder(const Problem& c) {
  const size_t n = c.n;
  std::vector<double> key(n, kInfinity);
  std::vector<int> parent(n, -1);
  std::vector<char> in(n, 0);
  key[0] = 0;
  for (size_t step = 0; step < n; ++step) {  // Prim, O(n^2)
    int u = -1;
    for (size_t v = 0; v < n; ++v) {
      if (!in[v] && (u < 0 || key[v] < key[u])) u = static_cast<int>(v);
    }
    in[u] = 1;
    for (size_t v = 0; v < n; ++v) {
      if (!in[v] && c(u, v) < key[v]) {
        key[v] = c(u, v);
        parent[v] = u;
      }
    }
  }
  std::vector<std::vector<uint32_t>> children(n);
  for (size_t v = 1; v < n; ++v) children[parent[v]].push_back(static_cast<uint32_t>(v));
  Path order;
  std::vector<uint32_t> stack{0};
  while (!stack.empty()) {
    const uint32_t u = stack.back();
    stack.pop_back();
    order.push_back(u);
    auto& ch = children[u];
    std::sort(ch.begin(), ch.end(), [&](uint32_t a, uint32_t b) { return c(u, a) > c(u, b); });
    stack.insert(stack.end(), ch.begin(), ch.end());  // nearest child visited first
  }
  return order;
}

TspResult MstSa(const Problem& c, const TspOptions& o) {
  Path current = MstPreorder(c);
  const double start_cost = Cost(c, current);
  const size_t n = current.size();
  double current_cost = start_cost;
  Path best = current;
  double best_cost = current_cost;
  if (n < 3) return {best, best_cost, start_cost};
  std::mt19937_64 rng(o.seed);
  double t = o.sa_initial_temperature;
  auto pick = [&] { return 1 + Below(rng, n - 1); };  // never position 0 (the start)
  for (int step = 0; step < o.sa_steps && !Cancelled(o); ++step) {
    Path candidates[4] = {current, current, current, current};
    {  // move one node
      const size_t a = pick(), b = pick();
      const uint32_t v = candidates[0][a];
      candidates[0].erase(candidates[0].begin() + a);
      candidates[0].insert(candidates[0].begin() + std::min(b, n - 1), v);
    }
    std::swap(candidates[1][pick()], candidates[1][pick()]);  // swap two
    {  // reverse one segment ("swap 2 edges")
      size_t a = pick(), b = pick();
      if (a > b) std::swap(a, b);
      std::reverse(candidates[2].begin() + a, candidates[2].begin() + b + 1);
    }
    {  // reverse two segments ("swap 3 edges")
      size_t cut[3] = {pick(), pick(), pick()};
      std::sort(cut, cut + 3);
      std::reverse(candidates[3].begin() + cut[0], candidates[3].begin() + cut[1] + 1);
      std::reverse(candidates[3].begin() + cut[1], candidates[3].begin() + cut[2] + 1);
    }
    int chosen = 0;
    double chosen_cost = Cost(c, candidates[0]);
    for (int k = 1; k < 4; ++k) {
      const double ck = Cost(c, candidates[k]);
      if (ck < chosen_cost) {
        chosen = k;
        chosen_cost = ck;
      }
    }
    const double delta = chosen_cost - current_cost;
    if (delta < 0 || Uniform(rng) < std::exp(-delta / std::max(t, 1e-300))) {
      current = std::move(candidates[chosen]);
      current_cost = chosen_cost;
      if (current_cost < best_cost) {
        best = current;
        best_cost = current_cost;
      }
    }
    t *= o.sa_cooling;
  }
  return {best, best_cost, start_cost};
}

TspResult HeldKarp(const Problem& c) {
  const size_t m = c.n - 1;  // waypoints 1..m
  const size_t full = (size_t{1} << m) - 1;
  std::vector<double> dp((full + 1) * m, kInfinity);
  std::vector<int8_t> from((full + 1) * m, -1);
  for (size_t j = 0; j < m; ++j) dp[(size_t{1} << j) * m + j] = c(0, j + 1);
  for (size_t mask = 1; mask <= full; ++mask) {
    for (size_t j = 0; j < m; ++j) {
      const double here = dp[mask * m + j];
      if (!(mask >> j & 1) || !std::isfinite(here)) continue;
      for (size_t k = 0; k < m; ++k) {
        if (mask >> k & 1) continue;
        const size_t next = mask | (size_t{1} << k);
        const double v = here + c(j + 1, k + 1);
        if (v < dp[next * m + k]) {
          dp[next * m + k] = v;
          from[next * m + k] = static_cast<int8_t>(j);
        }
      }
    }
  }
  size_t last = 0;
  double best = kInfinity;
  for (size_t j = 0; j < m; ++j) {
    const double v = dp[full * m + j] + (c.closed ? c(j + 1, 0) : 0.0);
    if (v < best) {
      best = v;
      last = j;
    }
  }
  Path rev;
  size_t mask = full;
  int j = static_cast<int>(last);
  while (j >= 0) {
    rev.push_back(static_cast<uint32_t>(j + 1));
    const int prev = from[mask * m + j];
    mask &= ~(size_t{1} << j);
    j = prev;
  }
  Path order{0};
  order.insert(order.end(), rev.rbegin(), rev.rend());
  return {order, best, best};
}

}  // namespace

absl::StatusOr<TspSolver> ParseTspSolver(const std::string& name) {
  if (name == "ils") return TspSolver::kIls;
  if (name == "mst_sa") return TspSolver::kMstSa;
  if (name == "exact") return TspSolver::kExact;
  return absl::InvalidArgumentError("unknown TSP solver '" + name +
                                    "' (known: ils, mst_sa, exact)");
}

const char* TspSolverName(TspSolver s) {
  switch (s) {
    case TspSolver::kIls:
      return "ils";
    case TspSolver::kMstSa:
      return "mst_sa";
    case TspSolver::kExact:
      return "exact";
  }
  return "?";
}

double PathCost(const CostMatrix& c, const std::vector<uint32_t>& order, bool return_to_start) {
  double sum = 0;
  for (size_t i = 0; i + 1 < order.size(); ++i) sum += c(order[i], order[i + 1]);
  if (return_to_start && order.size() > 1) sum += c(order.back(), order[0]);
  return sum;
}

absl::StatusOr<TspResult> SolveTsp(const CostMatrix& costs, const TspOptions& o) {
  if (costs.size() == 0) return absl::InvalidArgumentError("the TSP needs at least the start");
  for (size_t i = 0; i < costs.size(); ++i) {
    for (size_t j = 0; j < costs.size(); ++j) {
      if (std::isnan(costs(i, j)) || costs(i, j) < 0) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "cost (%d, %d) is %g: costs must be >= 0 or infinite", i, j, costs(i, j)));
      }
    }
  }
  if (costs.size() <= 2) {
    Path p(costs.size());
    std::iota(p.begin(), p.end(), 0u);
    const double c = PathCost(costs, p, o.return_to_start);
    return TspResult{p, c, c};
  }
  const Problem problem = MakeProblem(costs, o.return_to_start);
  TspResult r;
  switch (o.solver) {
    case TspSolver::kExact:
      if (costs.size() > kMaxExactTspWaypoints + 1) {
        return absl::InvalidArgumentError(
            absl::StrFormat("the exact solver takes at most %d waypoints (got %d); use ils",
                            kMaxExactTspWaypoints, costs.size() - 1));
      }
      r = HeldKarp(problem);
      break;
    case TspSolver::kMstSa:
      r = MstSa(problem, o);
      break;
    case TspSolver::kIls:
      r = Ils(problem, o);
      break;
  }
  if (Cancelled(o)) return absl::CancelledError("cancelled during tsp_order");
  r.cost = PathCost(costs, r.order, o.return_to_start);  // in real costs (may be infinite)
  r.start_cost = std::min(r.start_cost, kInfinity);
  return r;
}

}  // namespace covplan
