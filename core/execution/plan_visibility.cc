#include "core/execution/plan_visibility.h"

#include <algorithm>
#include <cmath>

#include "core/util/vec3_proto.h"
#include "core/viewpoints/self_occlusion_mask.h"
#include "core/viewpoints/viewpoint_stage.h"
#include "core/viewpoints/visibility.h"

namespace covplan {
namespace {

Candidate SensorPose(const v1::Viewpoint& vp) {
  Candidate c;
  c.sensor.position = ToVector3f(vp.position());
  c.sensor.rotation = Eigen::Quaternionf(
      static_cast<float>(vp.orientation().w()), static_cast<float>(vp.orientation().x()),
      static_cast<float>(vp.orientation().y()), static_cast<float>(vp.orientation().z()));
  c.base.position = ToVector3f(vp.base_position());
  return c;
}

SensorModel PlanSensor(const v1::Plan& plan) {
  const auto& sp = plan.sensor();
  return SensorModel{sp.horizontal_fov_deg(), sp.vertical_min_deg(), sp.vertical_max_deg(),
                     sp.min_range_m(), sp.max_range_m()};
}

VisibilityOptions PlanChecks(const v1::Plan& plan) {
  VisibilityOptions vo;
  if (plan.request().checks_size() > 0) {
    vo.checks.clear();
    for (const auto& name : plan.request().checks()) {
      if (auto c = ParseCheck(name); c.ok()) vo.checks.push_back(*c);
    }
  }
  // As the plan was made (plans from before the cull say nothing: exact).
  if (!plan.request().occlusion_cull()) vo.cull_samples = 0;
  return vo;
}

std::vector<std::vector<uint32_t>> Visible(const ModelBundle& bundle, const v1::Plan& plan,
                                           const SelfOcclusionMask& mask,
                                           const std::vector<Candidate>& cands, Context& ctx,
                                           absl::Status* status,
                                           std::shared_ptr<const std::vector<uint32_t>> only = {}) {
  VisibilityOptions vo = PlanChecks(plan);
  vo.only_targets = std::move(only);
  auto rewards = ComputeRewards(bundle, cands, PlanSensor(plan), &mask, vo, ctx);
  if (!rewards.ok()) {
    if (status != nullptr) *status = rewards.status();
    return std::vector<std::vector<uint32_t>>(cands.size());
  }
  return rewards->visible.ToLists();
}

}  // namespace

absl::StatusOr<std::shared_ptr<const PlanVisibility>> PlanVisibility::Compute(
    const ModelBundle& bundle, const v1::Plan& plan, Context& ctx) {
  auto v = std::make_shared<PlanVisibility>();
  v->bundle_ = &bundle;
  const auto& robot = bundle.manifest.params().robot();
  v->mask_ = std::make_unique<SelfOcclusionMask>(robot, MountPose(robot));
  v->plan_ = plan;
  std::vector<Candidate> cands;
  for (const auto& vp : plan.viewpoints()) cands.push_back(SensorPose(vp));
  absl::Status st;
  v->visible_ = Visible(bundle, plan, *v->mask_, cands, ctx, &st);
  if (!st.ok()) return st;
  v->cover_count_.assign(bundle.targets.size(), 0);
  for (const auto& vis : v->visible_) {
    for (uint32_t t : vis) {
      if (t < v->cover_count_.size()) v->cover_count_[t]++;
    }
  }
  for (uint32_t c : v->cover_count_) v->covered_ += c > 0;
  return std::shared_ptr<const PlanVisibility>(std::move(v));
}

std::vector<std::vector<uint32_t>> PlanVisibility::VisibleFrom(
    int k, const std::vector<Eigen::Vector3f>& bases,
    std::shared_ptr<const std::vector<uint32_t>> only) const {
  const v1::Viewpoint& vp = plan_.viewpoints(k);
  const Candidate original = SensorPose(vp);
  std::vector<Candidate> cands;
  for (const auto& b : bases) {
    Candidate c = original;
    c.sensor.position += b - original.base.position;
    c.base.position = b;
    cands.push_back(c);
  }
  Context quiet;
  return Visible(*bundle_, plan_, *mask_, cands, quiet, nullptr, std::move(only));
}

StopRelocation PlanVisibility::Relocation(double min_kept_share) const {
  return [this, min_kept_share](int k, const std::vector<Eigen::Vector3f>& bases) -> int {
    if (k < 0 || k >= static_cast<int>(visible_.size()) || bases.empty()) return -1;
    auto own = std::make_shared<std::vector<uint32_t>>();  // the targets only this stop sees
    for (uint32_t t : visible_[k]) {
      if (cover_count_[t] == 1) own->push_back(t);
    }
    const double need = min_kept_share * static_cast<double>(own->size());
    const Eigen::Vector3f origin = ToVector3f(plan_.viewpoints(k).base_position());
    auto ring = [&](size_t i) {
      return std::round((bases[i] - origin).head<2>().norm() * 10.0f);  // 0.1 m bins
    };
    size_t i = 0;
    while (i < bases.size()) {  // ring by ring, nearest first
      size_t j = i;
      while (j < bases.size() && ring(j) <= ring(i) + 1.0f) ++j;
      const std::vector<Eigen::Vector3f> batch(bases.begin() + i, bases.begin() + j);
      const auto seen = VisibleFrom(k, batch, own);
      int best = -1;
      size_t best_kept = 0;
      for (size_t c = 0; c < batch.size(); ++c) {
        const size_t kept = seen[c].size();  // of `own`, the only targets tested
        if (static_cast<double>(kept) + 1e-9 < need) continue;
        if (best < 0 || kept > best_kept) {
          best = static_cast<int>(c);
          best_kept = kept;
        }
      }
      if (best >= 0) return static_cast<int>(i) + best;
      i = j;
    }
    return -1;
  };
}

}  // namespace covplan
