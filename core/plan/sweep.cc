#include "core/plan/sweep.h"

#include <chrono>
#include <map>

#include "absl/strings/str_format.h"
#include "core/plan/plan_options.h"
#include "core/util/stages.h"

namespace covplan {
namespace {

std::vector<v1::PlanOptions> Combinations(const v1::PlanOptions& base, const v1::SweepAxes& a) {
  std::vector<v1::PlanOptions> rows{base};
  auto expand = [&](auto&& values, auto&& set) {
    if (values.empty()) return;
    std::vector<v1::PlanOptions> next;
    for (const auto& row : rows) {
      for (const auto& v : values) {
        v1::PlanOptions o = row;
        set(o, v);
        next.push_back(std::move(o));
      }
    }
    rows = std::move(next);
  };
  expand(a.candidate_spacing_m(),
         [](v1::PlanOptions& o, double v) { o.set_candidate_spacing_m(v); });
  expand(a.overlap_factor(), [](v1::PlanOptions& o, double v) { o.set_overlap_factor(v); });
  expand(a.selector(), [](v1::PlanOptions& o, const std::string& v) { o.set_selector(v); });
  expand(a.min_reward(), [](v1::PlanOptions& o, uint32_t v) { o.set_min_reward(v); });
  expand(a.tsp(), [](v1::PlanOptions& o, const std::string& v) { o.set_tsp(v); });
  return rows;
}

// What the reward stage depends on: everything but the selection and TSP options.
std::string RewardKey(v1::PlanOptions o) {
  o.clear_selector();
  o.clear_min_reward();
  o.clear_max_lost();
  o.clear_tsp();
  o.clear_return_to_start();
  std::string key;
  o.SerializeToString(&key);
  return key;
}

}  // namespace

absl::Status CheckSweepSize(const v1::SweepAxes& axes) {
  size_t count = 1;
  for (int n : {axes.min_reward_size(), axes.overlap_factor_size(), axes.selector_size(),
                axes.tsp_size(), axes.candidate_spacing_m_size()}) {
    count *= std::max(1, n);
  }
  if (count > kMaxSweepRows) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "the sweep has %d combinations; at most %d are allowed", count, kMaxSweepRows));
  }
  return absl::OkStatus();
}

absl::StatusOr<v1::SweepResult> RunSweep(const ModelBundle& bundle, const v1::PlanOptions& base,
                                         const v1::SweepAxes& axes, Context& ctx) {
  if (auto s = CheckSweepSize(axes); !s.ok()) return s;
  const std::vector<v1::PlanOptions> rows = Combinations(base, axes);
  std::map<std::string, ViewpointResult> rewards;
  v1::SweepResult result;
  for (size_t i = 0; i < rows.size(); ++i) {
    if (auto s = ctx.CheckCancelled(stages::kSweep); !s.ok()) return s;
    const auto t0 = std::chrono::steady_clock::now();
    v1::SweepRow* row = result.add_rows();
    *row->mutable_options() = rows[i];
    auto request = ToPlanRequest(rows[i], bundle);
    if (!request.ok()) {
      row->set_error(std::string(request.status().message()));
      continue;
    }
    // The row says which selector ran, also where its options left it to the default.
    row->mutable_options()->set_selector(SelectorName(request->viewpoints.selection.selector));
    Context quiet;  // per-row stages are not the sweep's progress
    quiet.set_cancel_token(ctx.cancel_token());
    const std::string key = RewardKey(rows[i]);
    auto it = rewards.find(key);
    row->set_reward_reused(it != rewards.end());
    if (it == rewards.end()) {
      auto r = ComputeRewardsOnly(bundle, request->viewpoints, quiet);
      if (!r.ok()) {
        if (r.status().code() == absl::StatusCode::kCancelled) return r.status();
        row->set_error(std::string(r.status().message()));
        continue;
      }
      it = rewards.emplace(key, std::move(*r)).first;
      result.set_reward_computations(result.reward_computations() + 1);
    }
    auto plan = BuildPlanFromRewards(bundle, *request, it->second, quiet);
    if (!plan.ok()) {
      row->set_error(std::string(plan.status().message()));
    } else {
      const auto& m = plan->plan.metrics();
      row->set_viewpoint_count(m.viewpoint_count());
      row->set_coverage_ratio(m.coverage_ratio());
      row->set_path_length_m(m.path_length_m());
    }
    row->set_seconds(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    ctx.Progress(stages::kSweep, i + 1, rows.size(), "rows");
  }
  return result;
}

}  // namespace covplan
