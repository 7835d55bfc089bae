#include "core/viewpoints/cover_mip.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

#include "CbcEventHandler.hpp"
#include "CbcModel.hpp"
#include "CbcStrategy.hpp"
#include "ClpEventHandler.hpp"
#include "ClpSimplex.hpp"
#include "CoinPackedMatrix.hpp"
#include "OsiClpSolverInterface.hpp"
#include "absl/strings/str_format.h"

namespace covplan {
namespace {

// Stops the search when the caller's cancel flag is set or the deadline has passed (CBC reads
// its own time limit only between nodes; this also fires after heuristics and cut passes).
class StopHandler : public CbcEventHandler {
 public:
  StopHandler(const std::atomic<bool>* cancel, std::chrono::steady_clock::time_point deadline)
      : cancel_(cancel), deadline_(deadline) {}
  CbcAction event(CbcEvent) override {
    if (cancel_ != nullptr && cancel_->load(std::memory_order_relaxed)) return stop;
    if (std::chrono::steady_clock::now() > deadline_) {
      timed_out_ = true;
      return stop;
    }
    return noAction;
  }
  CbcEventHandler* clone() const override { return new StopHandler(*this); }
  bool timed_out() const { return timed_out_; }

 private:
  const std::atomic<bool>* cancel_;
  std::chrono::steady_clock::time_point deadline_;
  bool timed_out_ = false;
};

// Stops a Clp solve (the LP bound's, and those CBC runs on its copy of the solver) within an
// iteration of the caller's cancel flag: one resolve of a large LP can take seconds.
class ClpCancelHandler : public ClpEventHandler {
 public:
  explicit ClpCancelHandler(const std::atomic<bool>* cancel) : cancel_(cancel) {}
  int event(Event e) override {
    if (e == endOfIteration && cancel_ != nullptr && cancel_->load(std::memory_order_relaxed)) {
      return 0;  // stopped by the event: status 5, the solve returns
    }
    return -1;
  }
  ClpEventHandler* clone() const override { return new ClpCancelHandler(*this); }

 private:
  const std::atomic<bool>* cancel_;
};

// Candidates kept for the program: each sees something and no other kept candidate of lower
// or equal cost sees a superset of its groups (ties: the lower index stays). Checks stop after
// a work budget or at a cancel; the candidates not yet checked are kept.
std::vector<uint32_t> UndominatedCandidates(const CoverInstance& in,
                                            const std::vector<double>& cost,
                                            const std::atomic<bool>* cancel) {
  const uint32_t n = in.candidate_count;
  auto size_of = [&](uint32_t c) { return in.candidate_start[c + 1] - in.candidate_start[c]; };
  std::vector<uint32_t> kept;
  int64_t budget = 400'000'000;  // group look-ups
  for (uint32_t c = 0; c < n; ++c) {
    const uint32_t size = size_of(c);
    if (size == 0) continue;
    bool dominated = false;
    if (budget > 0 && !(cancel != nullptr && cancel->load(std::memory_order_relaxed))) {
      // Any dominator sees c's rarest group.
      const auto gb = in.candidate_groups.begin() + in.candidate_start[c];
      const auto ge = in.candidate_groups.begin() + in.candidate_start[c + 1];
      const uint32_t rarest = *std::min_element(gb, ge, [&](uint32_t a, uint32_t b) {
        return in.group_start[a + 1] - in.group_start[a] <
               in.group_start[b + 1] - in.group_start[b];
      });
      for (uint32_t k = in.group_start[rarest]; k < in.group_start[rarest + 1] && !dominated; ++k) {
        const uint32_t d = in.group_candidates[k];
        if (d == c || size_of(d) < size || cost[d] > cost[c]) continue;
        if (size_of(d) == size && cost[d] == cost[c] && d > c) continue;  // the lower index stays
        budget -= size;
        dominated = SeesAllGroupsOf(in, d, c);
      }
    }
    if (!dominated) kept.push_back(c);
  }
  return kept;
}

// A cover in kept candidates only: each removed candidate is replaced by a kept one of no higher
// cost that sees all of its groups (the end of its dominance chain), so the coverage does not
// drop and the cost does not grow.
std::vector<uint32_t> MapToKept(const CoverInstance& in, const std::vector<int>& column_of,
                                const std::vector<double>& cost,
                                const std::vector<uint32_t>& cover) {
  std::vector<char> take(in.candidate_count, 0);
  for (uint32_t c : cover) {
    if (column_of[c] >= 0) {
      take[c] = 1;
      continue;
    }
    if (in.candidate_start[c] == in.candidate_start[c + 1]) continue;  // sees nothing
    const uint32_t g0 = in.candidate_groups[in.candidate_start[c]];
    for (uint32_t k = in.group_start[g0]; k < in.group_start[g0 + 1]; ++k) {
      const uint32_t d = in.group_candidates[k];
      if (column_of[d] < 0 || cost[d] > cost[c]) continue;
      if (SeesAllGroupsOf(in, d, c)) {
        take[d] = 1;
        break;
      }
    }
  }
  std::vector<uint32_t> out;
  for (uint32_t c = 0; c < in.candidate_count; ++c) {
    if (take[c]) out.push_back(c);
  }
  return out;
}

// The most groups a cutting-plane round adds: an LP over 2,000 groups of a building solves in a
// fraction of a second, over 17,000 in 20 s.
constexpr size_t kRowsPerRound = 1500;

// Appends group g's kept candidates (their program columns) with coefficient 1 to a row.
void AppendCandidates(const CoverInstance& in, const std::vector<int>& column_of, uint32_t g,
                      std::vector<int>& index, std::vector<double>& value) {
  for (uint32_t k = in.group_start[g]; k < in.group_start[g + 1]; ++k) {
    const int col = column_of[in.group_candidates[k]];
    if (col >= 0) {
      index.push_back(col);
      value.push_back(1.0);
    }
  }
}

// A covering program's rows: each row is a group's candidates, weighted.
struct Rows {
  std::vector<uint32_t> group;  // whose candidates the row has
  std::vector<double> weight;
};

// The program min cost.x s.t. sum_{c sees row r} x_c >= y_r, sum_r weight_r y_r >= required
// (or sum x >= 1 per row when required is all of the rows' weight), in an Osi solver.
void LoadProgram(const CoverInstance& in, const std::vector<uint32_t>& kept,
                 const std::vector<int>& column_of, const std::vector<double>& cost,
                 const Rows& rows, double required, OsiClpSolverInterface& solver) {
  double total = 0;
  for (double w : rows.weight) total += w;
  const bool partial = required < total - 1e-9;
  const int n_x = static_cast<int>(kept.size());
  const int n_rows = static_cast<int>(rows.group.size());
  const int n_cols = n_x + (partial ? n_rows : 0);
  std::vector<int> index, length;
  std::vector<double> value, row_lb, row_ub;
  std::vector<CoinBigIndex> row_start;
  for (int r = 0; r < n_rows; ++r) {
    const uint32_t g = rows.group[r];
    row_start.push_back(static_cast<CoinBigIndex>(index.size()));
    AppendCandidates(in, column_of, g, index, value);
    if (partial) {
      index.push_back(n_x + r);
      value.push_back(-1.0);
    }
    length.push_back(static_cast<int>(index.size()) - row_start.back());
    row_lb.push_back(partial ? 0.0 : 1.0);
    row_ub.push_back(COIN_DBL_MAX);
  }
  if (partial) {
    row_start.push_back(static_cast<CoinBigIndex>(index.size()));
    for (int r = 0; r < n_rows; ++r) {
      index.push_back(n_x + r);
      value.push_back(rows.weight[r]);
    }
    length.push_back(n_rows);
    row_lb.push_back(required);
    row_ub.push_back(COIN_DBL_MAX);
  }
  const CoinPackedMatrix matrix(/*colordered=*/false, /*minor=*/n_cols,
                                /*major=*/static_cast<int>(row_lb.size()),
                                static_cast<CoinBigIndex>(index.size()), value.data(), index.data(),
                                row_start.data(), length.data());
  std::vector<double> col_lb(n_cols, 0.0), col_ub(n_cols, 1.0), objective(n_cols, 0.0);
  for (int k = 0; k < n_x; ++k) objective[k] = cost[kept[k]];
  solver.messageHandler()->setLogLevel(0);
  solver.setHintParam(OsiDoReducePrint, true, OsiHintTry);
  solver.loadProblem(matrix, col_lb.data(), col_ub.data(), objective.data(), row_lb.data(),
                     row_ub.data());
}

// The LP relaxation of the whole program by cutting planes, in the complementary form
//   min cost.x  s.t.  sum_{c sees g} x_c + z_g >= 1,  sum_g weight_g z_g <= observable - required
// (z_g: the share of g left uncovered). Groups start out left out (as if covered: a relaxation
// of the whole at every step, so every value is a lower bound); each round adds, as a column z_g
// and a row, the groups whose row the LP's x violates most, and the dual simplex resumes from
// the last basis, until none is violated, time is up, or the value reaches `enough`. Returns the
// last LP value; `active` gets the groups the LP ended with.
double LpBound(const CoverInstance& in, const std::vector<uint32_t>& kept,
               const std::vector<int>& column_of, const std::vector<double>& cost,
               const std::vector<uint32_t>& first_groups, uint64_t required, double time_limit_s,
               double enough, const std::atomic<bool>* cancel, int* rounds,
               std::vector<char>& active, bool* converged) {
  *converged = false;  // also set when the value reaches `enough`: nothing more is needed
  const auto started = std::chrono::steady_clock::now();
  auto elapsed_s = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  };
  const size_t groups = in.group_count();
  const int n_x = static_cast<int>(kept.size());
  const double allowed = static_cast<double>(in.observable_weight - required);
  const bool partial = allowed > 0;
  OsiClpSolverInterface lp;
  lp.messageHandler()->setLogLevel(0);
  lp.setHintParam(OsiDoReducePrint, true, OsiHintTry);
  ClpCancelHandler stop_on_cancel(cancel);
  lp.getModelPtr()->passInEventHandler(&stop_on_cancel);
  lp.setHintParam(OsiDoPresolveInInitial, false, OsiHintDo);
  {
    // x only, and the budget row (empty until z columns come).
    std::vector<double> col_lb(n_x, 0.0), col_ub(n_x, 1.0), objective(n_x);
    for (int k = 0; k < n_x; ++k) objective[k] = cost[kept[k]];
    CoinPackedMatrix empty(/*colordered=*/true, 0, 0);
    empty.setDimensions(partial ? 1 : 0, n_x);
    const double budget_lb = -COIN_DBL_MAX, budget_ub = allowed;
    lp.loadProblem(empty, col_lb.data(), col_ub.data(), objective.data(),
                   partial ? &budget_lb : nullptr, partial ? &budget_ub : nullptr);
  }
  active.assign(groups, 0);
  // Adds the groups as z columns (one entry each, in the budget row) and rows, in two batch
  // calls: Osi's one-at-a-time addCol/addRow copy the whole matrix each time.
  auto add_groups = [&](const std::vector<uint32_t>& add) {
    std::vector<uint32_t> fresh;
    for (uint32_t g : add) {
      if (!active[g]) {
        active[g] = 1;
        fresh.push_back(g);
      }
    }
    if (fresh.empty()) return;
    const int first_z = lp.getNumCols();
    const int n = static_cast<int>(fresh.size());
    if (partial) {
      std::vector<CoinBigIndex> starts(n + 1);
      std::vector<int> rows(n, 0);
      std::vector<double> weights(n), lb(n, 0.0), ub(n, 1.0), obj(n, 0.0);
      for (int i = 0; i <= n; ++i) starts[i] = i;
      for (int i = 0; i < n; ++i) weights[i] = in.group_weight[fresh[i]];
      lp.addCols(n, starts.data(), rows.data(), weights.data(), lb.data(), ub.data(), obj.data());
    }
    std::vector<CoinBigIndex> starts{0};
    std::vector<int> index;
    std::vector<double> value, lb(n, 1.0), ub(n, COIN_DBL_MAX);
    for (int i = 0; i < n; ++i) {
      AppendCandidates(in, column_of, fresh[i], index, value);
      if (partial) {
        index.push_back(first_z + i);
        value.push_back(1.0);
      }
      starts.push_back(static_cast<CoinBigIndex>(index.size()));
    }
    lp.addRows(n, starts.data(), index.data(), value.data(), lb.data(), ub.data());
  };
  add_groups(first_groups);
  double bound = 0;
  for (int round = 0;; ++round) {
    // Clp reads its own clock during a solve: one resolve of a large LP can take longer than
    // the whole budget. A solve stopped by it is not optimal, and the last value stands.
    lp.getModelPtr()->setMaximumSeconds(std::max(time_limit_s - elapsed_s(), 0.1));
    if (round == 0) {
      lp.initialSolve();
    } else {
      lp.resolve();
    }
    *rounds = round + 1;
    if (!lp.isProvenOptimal()) break;
    bound = std::max(bound, lp.getObjValue());
    if (bound >= enough) {  // the caller's cover is proven optimal
      *converged = true;
      break;
    }
    if (elapsed_s() >= time_limit_s || (cancel != nullptr && cancel->load())) break;
    const double* x = lp.getColSolution();
    std::vector<std::pair<double, uint32_t>> violated;
    for (uint32_t g = 0; g < groups; ++g) {
      if (active[g]) continue;
      double sum = 0;
      for (uint32_t k = in.group_start[g]; k < in.group_start[g + 1] && sum < 1; ++k) {
        const int col = column_of[in.group_candidates[k]];
        if (col >= 0) sum += x[col];
      }
      if (sum < 1 - 1e-6) violated.push_back({(1 - sum) * in.group_weight[g], g});
    }
    if (violated.empty()) {
      *converged = true;  // the whole LP's optimum
      break;
    }
    std::stable_sort(violated.begin(), violated.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    if (violated.size() > kRowsPerRound) violated.resize(kRowsPerRound);
    std::vector<uint32_t> add;
    for (const auto& [v, g] : violated) add.push_back(g);
    add_groups(add);
  }
  return bound;
}

struct MipAnswer {
  bool has_solution = false;
  std::vector<uint32_t> chosen;  // CBC's best, in candidate indices (may be empty)
  double bound = 0;              // CBC's best possible objective
  bool time_limited = false, node_limited = false, cancelled = false;
  int nodes = 0;
};

// CBC on the program restricted to the active groups, the others counted as covered: a
// relaxation of the whole, so CBC's bound is a bound of the whole, and an answer of it is a
// cover of the whole only where it covers `required` on all groups (the caller checks).
MipAnswer SolveOnGroups(const CoverInstance& in, const std::vector<uint32_t>& kept,
                        const std::vector<int>& column_of, const std::vector<double>& cost,
                        bool integer_costs, const std::vector<char>& active, uint64_t required,
                        const std::vector<uint32_t>& incumbent, double time_limit_s,
                        const MipOptions& o) {
  Rows rows;
  double active_weight = 0;
  for (uint32_t g = 0; g < in.group_count(); ++g) {
    if (!active[g]) continue;
    rows.group.push_back(g);
    rows.weight.push_back(in.group_weight[g]);
    active_weight += in.group_weight[g];
  }
  const double free_weight = static_cast<double>(in.observable_weight) - active_weight;
  const double required_active = std::max(0.0, static_cast<double>(required) - free_weight);
  OsiClpSolverInterface solver;
  LoadProgram(in, kept, column_of, cost, rows, required_active, solver);
  ClpCancelHandler stop_on_cancel(o.cancel);  // cloned into CBC's copies of the solver
  solver.getModelPtr()->passInEventHandler(&stop_on_cancel);
  const int n_x = static_cast<int>(kept.size());
  for (int k = 0; k < n_x; ++k) solver.setInteger(k);
  const int n_cols = solver.getNumCols();
  const bool partial = n_cols > n_x;

  CbcModel model(solver);
  model.setLogLevel(0);
  model.messageHandler()->setLogLevel(0);
  CbcStrategyDefault strategy(/*cutsOnlyAtRoot=*/1, /*numberStrong=*/3, /*numberBeforeTrust=*/0);
  model.setStrategy(strategy);
  model.setNumberThreads(0);
  model.setRandomSeed(static_cast<int>(o.seed % 0x7FFFFFFF) + 1);
  model.setMaximumSeconds(std::max(time_limit_s, 0.1));
  model.setMaximumNodes(o.max_nodes);
  if (integer_costs) model.setAllowableGap(1.0 - 1e-6);
  StopHandler handler(o.cancel, std::chrono::steady_clock::now() +
                                    std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                        std::chrono::duration<double>(time_limit_s)));
  model.passInEventHandler(&handler);
  {
    // The incumbent: a cover of the whole, so of this relaxation too.
    std::vector<double> start(n_cols, 0.0);
    double start_value = 0;
    const std::vector<char> covered = CoveredGroups(in, incumbent);
    for (uint32_t c : incumbent) {
      start[column_of[c]] = 1.0;
      start_value += cost[c];
    }
    if (partial) {
      for (size_t r = 0; r < rows.group.size(); ++r) start[n_x + r] = covered[rows.group[r]];
    }
    model.setBestSolution(start.data(), n_cols, start_value, /*check=*/true);
  }
  model.branchAndBound();
  MipAnswer out;
  out.nodes = model.getNodeCount();
  out.cancelled = o.cancel != nullptr && o.cancel->load();
  const auto* used = dynamic_cast<const StopHandler*>(model.getEventHandler());
  out.time_limited = model.isSecondsLimitReached() || (used != nullptr && used->timed_out());
  out.node_limited = model.isNodeLimitReached();
  out.bound = model.isProvenOptimal() ? model.getObjValue() : model.getBestPossibleObjValue();
  if (const double* best = model.bestSolution(); best != nullptr) {
    out.has_solution = true;
    for (int k = 0; k < n_x; ++k) {
      if (best[k] > 0.5) out.chosen.push_back(kept[k]);
    }
  }
  return out;
}

}  // namespace

absl::StatusOr<MipCover> SolveCoverMip(const CoverInstance& in, uint64_t required,
                                       const std::vector<uint32_t>& warm_start,
                                       const MipOptions& o) {
  if (required > in.observable_weight) {
    return absl::InvalidArgumentError("the cover asks for more weight than candidates see");
  }
  if (!o.cost.empty() && o.cost.size() != in.candidate_count) {
    return absl::InvalidArgumentError("one cost per candidate is needed");
  }
  for (double c : o.cost) {
    if (!(c >= 0) || !std::isfinite(c)) {
      return absl::InvalidArgumentError("candidate costs must be finite and >= 0");
    }
  }
  if (CoveredWeight(in, warm_start) < required) {
    return absl::InvalidArgumentError("the warm start does not cover the required weight");
  }
  const auto started = std::chrono::steady_clock::now();
  auto elapsed_s = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  };
  std::vector<double> cost = o.cost;
  if (cost.empty()) cost.assign(in.candidate_count, 1.0);
  bool integer_costs = true;
  for (double c : cost) integer_costs = integer_costs && c == std::round(c);
  auto cost_of = [&](const std::vector<uint32_t>& cover) {
    double v = 0;
    for (uint32_t c : cover) v += cost[c];
    return v;
  };

  MipCover out;
  const std::vector<uint32_t> kept = UndominatedCandidates(in, cost, o.cancel);
  std::vector<int> column_of(in.candidate_count, -1);
  for (size_t k = 0; k < kept.size(); ++k) column_of[kept[k]] = static_cast<int>(k);
  out.columns = kept.size();
  out.seconds_reduce = elapsed_s();
  std::vector<uint32_t> incumbent = MapToKept(in, column_of, cost, warm_start);
  if (CoveredWeight(in, incumbent) < required || cost_of(incumbent) > cost_of(warm_start)) {
    return absl::InternalError("a dominated candidate of the warm start has no kept superset");
  }
  // The bound first (the LP's cutting planes find the groups that matter), then CBC on those
  // groups, adding the groups its answer leaves uncovered until the answer covers `required`.
  std::vector<uint32_t> first;
  {
    const std::vector<char> covered = CoveredGroups(in, incumbent);
    for (uint32_t g = 0; g < in.group_count(); ++g) {
      if (!covered[g]) first.push_back(g);  // what the incumbent leaves: where it is tight
    }
    std::vector<uint32_t> heavy(in.group_count());
    for (uint32_t g = 0; g < in.group_count(); ++g) heavy[g] = g;
    std::stable_sort(heavy.begin(), heavy.end(), [&](uint32_t a, uint32_t b) {
      return in.group_weight[a] > in.group_weight[b];
    });
    heavy.resize(std::min(heavy.size(), kRowsPerRound));
    first.insert(first.end(), heavy.begin(), heavy.end());
  }
  std::vector<char> active;
  bool lp_converged = false;
  // With integer costs, a bound above objective - 1 proves the warm start optimal.
  // (the test below rounds bound - 1e-6 up, so the margin here is larger).
  const double enough = integer_costs ? cost_of(incumbent) - 1 + 1e-5 : cost_of(incumbent);
  double bound = LpBound(in, kept, column_of, cost, first, required, 0.5 * o.time_limit_s, enough,
                         o.cancel, &out.rounds, active, &lp_converged);
  // The groups CBC starts from then depend on how far the LP got in its time.
  if (!lp_converged) out.time_limited = true;
  out.root_bound = bound;
  out.seconds_bound = elapsed_s() - out.seconds_reduce;
  // The warm start may already meet the LP's bound.
  bool proven = cost_of(incumbent) - (integer_costs ? std::ceil(bound - 1e-6) : bound) < 1e-9;
  // CBC's root solves that LP again, then cuts it, and reads no clock meanwhile: an LP that
  // did not converge in its half of the time would run CBC's root past the deadline.
  out.cbc_skipped = !proven && !lp_converged;
  while (!proven && lp_converged && !(o.cancel != nullptr && o.cancel->load())) {
    const MipAnswer mip = SolveOnGroups(in, kept, column_of, cost, integer_costs, active, required,
                                        incumbent, o.time_limit_s - elapsed_s(), o);
    ++out.rounds;
    out.nodes += mip.nodes;
    out.time_limited = out.time_limited || mip.time_limited;
    out.node_limited = out.node_limited || mip.node_limited;
    out.cancelled = mip.cancelled;
    const bool limited = mip.time_limited || mip.node_limited || mip.cancelled;
    bound = std::max(bound, mip.bound);  // a relaxation's bound
    if (!mip.has_solution) break;
    if (CoveredWeight(in, mip.chosen) >= required) {
      if (cost_of(mip.chosen) < cost_of(incumbent)) incumbent = mip.chosen;
      proven = !limited;  // optimal for a relaxation and a cover of the whole
      break;
    }
    if (limited) break;
    if (elapsed_s() >= o.time_limit_s) {
      out.time_limited = true;
      break;
    }
    // The heaviest groups its answer leaves uncovered that the program did not have.
    const std::vector<char> covered = CoveredGroups(in, mip.chosen);
    std::vector<uint32_t> missing;
    for (uint32_t g = 0; g < in.group_count(); ++g) {
      if (!covered[g] && !active[g]) missing.push_back(g);
    }
    if (missing.empty()) break;  // not expected: then the answer would cover `required`
    std::stable_sort(missing.begin(), missing.end(), [&](uint32_t a, uint32_t b) {
      return in.group_weight[a] > in.group_weight[b];
    });
    if (missing.size() > kRowsPerRound) missing.resize(kRowsPerRound);
    for (uint32_t g : missing) active[g] = 1;
  }
  out.cancelled = o.cancel != nullptr && o.cancel->load();
  out.rows = static_cast<size_t>(std::count(active.begin(), active.end(), 1));
  out.seconds_mip = elapsed_s() - out.seconds_bound - out.seconds_reduce;
  out.chosen = incumbent;
  std::sort(out.chosen.begin(), out.chosen.end());
  out.objective = cost_of(out.chosen);
  if (proven) bound = out.objective;
  if (integer_costs) bound = std::ceil(bound - 1e-6);
  out.lower_bound = std::min(bound, out.objective);
  out.optimal = out.objective - out.lower_bound < (integer_costs ? 1.0 - 1e-6 : 1e-9);
  return out;
}

}  // namespace covplan
