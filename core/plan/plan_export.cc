#include "core/plan/plan_export.h"

#include <google/protobuf/util/json_util.h>

#include <cmath>

#include "absl/strings/str_format.h"
#include "core/util/byte_io.h"
#include "core/util/file_io.h"

namespace covplan {
Eigen::Vector3d OriginOffset(const ModelBundle& bundle) {
  const v1::Vec3& o = bundle.manifest.origin_offset_m();
  return Eigen::Vector3d(o.x(), o.y(), o.z());
}

void ToModelFrame(const ModelBundle& bundle, v1::Plan& plan) {
  const Eigen::Vector3d o = OriginOffset(bundle);
  if (o.isZero()) return;
  auto move = [&](v1::Vec3* v) {
    v->set_x(v->x() + o.x());
    v->set_y(v->y() + o.y());
    v->set_z(v->z() + o.z());
  };
  move(plan.mutable_start());
  move(plan.mutable_request()->mutable_start_requested());
  for (auto& v : *plan.mutable_viewpoints()) {
    move(v.mutable_position());
    move(v.mutable_base_position());
  }
  for (auto& p : *plan.mutable_route()) move(&p);
  for (auto& u : *plan.mutable_coverage()->mutable_unreachable_parts()) move(u.mutable_location());
  for (auto& s : *plan.mutable_coverage()->mutable_storeys())
    s.set_elevation_m(s.elevation_m() + o.z());
  for (auto& u : *plan.mutable_coverage()->mutable_unreachable_parts()) {
    u.set_elevation_m(u.elevation_m() + o.z());
  }
}

v1::Plan ViewpointsToPlan(const ModelBundle& bundle, const v1::SensorProfile& sensor,
                          const ViewpointResult& r, const Context& ctx,
                          const std::vector<uint32_t>* order) {
  v1::Plan plan;
  plan.set_robot(bundle.manifest.params().robot().name());
  plan.set_model_key(bundle.manifest.key());
  plan.set_frame_id(bundle.manifest.ifc_schema().empty() ? "model" : "ifc_project");
  plan.set_length_unit("m");
  plan.set_up_axis("z");
  SetVec(plan.mutable_start(), r.candidates.start.position);
  auto* s = plan.mutable_sensor();
  s->set_name(sensor.name());
  s->set_horizontal_fov_deg(sensor.horizontal_fov_deg());
  s->set_vertical_min_deg(sensor.vertical_min_deg());
  s->set_vertical_max_deg(sensor.vertical_max_deg());
  s->set_min_range_m(sensor.min_range_m());
  s->set_max_range_m(sensor.max_range_m());
  const size_t stops = order != nullptr ? order->size() : r.selection.chosen.size();
  for (size_t i = 0; i < stops; ++i) {
    const size_t k = order != nullptr ? (*order)[i] : i;
    const uint32_t c = r.selection.chosen[k];
    const Candidate& cand = r.candidates.candidates[c];
    auto* v = plan.add_viewpoints();
    SetVec(v->mutable_position(), cand.sensor.position);
    auto* q = v->mutable_orientation();
    q->set_w(cand.sensor.rotation.w());
    q->set_x(cand.sensor.rotation.x());
    q->set_y(cand.sensor.rotation.y());
    q->set_z(cand.sensor.rotation.z());
    SetVec(v->mutable_base_position(), cand.base.position);
    const Eigen::Vector3f forward = cand.base.rotation * Eigen::Vector3f::UnitX();
    v->set_base_yaw_deg(std::atan2(forward.y(), forward.x()) * 180.0 / M_PI);
    v->set_reward(r.selection.rewards[k]);
    v->set_storey(cand.storey);
    v->set_candidate_index(c);
    v->set_visible_target_count(static_cast<uint32_t>(r.rewards.visible[c].size()));
  }
  auto* m = plan.mutable_metrics();
  m->set_viewpoint_count(static_cast<uint32_t>(r.selection.chosen.size()));
  m->set_target_point_count(static_cast<uint32_t>(bundle.targets.size()));
  m->set_covered_target_count(static_cast<uint32_t>(r.selection.covered));
  m->set_coverage_ratio(bundle.targets.empty()
                            ? 0.0
                            : static_cast<double>(r.selection.covered) / bundle.targets.size());
  m->set_candidate_count(static_cast<uint32_t>(r.candidates.candidates.size()));
  m->set_refined_candidate_count(static_cast<uint32_t>(r.refined_candidates));
  m->set_refinement_rounds_run(static_cast<uint32_t>(r.refinement_rounds_run));
  m->set_unseen_target_count(static_cast<uint32_t>(r.selection.unseen));
  m->set_below_min_reward_target_count(static_cast<uint32_t>(r.selection.below_min_reward));
  m->set_viewpoint_lower_bound(r.selection.lower_bound);
  m->set_viewpoint_count_optimal(r.selection.proven_optimal);
  for (const auto& [stage, seconds] : ctx.timings()) {
    auto* t = m->add_stage_seconds();
    t->set_stage(stage);
    t->set_seconds(seconds);
  }
  m->set_cull_ray_count(r.rewards.stats.cull_rays);
  m->set_culled_target_pairs(r.rewards.stats.culled);
  for (Check check : r.rewards.chain) {
    const int k = static_cast<int>(check);
    auto* c = m->add_checks();
    c->set_check(CheckName(check));
    c->set_tested(r.rewards.stats.tested[k]);
    c->set_passed(r.rewards.stats.passed[k]);
  }
  for (const auto& w : ctx.warnings()) plan.add_warnings(w);
  return plan;
}

std::string PlanToJson(const v1::Plan& plan) {
  std::string json;
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  (void)google::protobuf::util::MessageToJsonString(plan, &json, options);
  return json;
}

absl::Status WritePointsPly(const std::string& path, const std::vector<Eigen::Vector3f>& points,
                            const std::vector<std::array<uint8_t, 3>>& colours) {
  return WriteFileAtomic(path, EncodePointsPly(points, colours));
}

std::string EncodePointsPly(const std::vector<Eigen::Vector3f>& points,
                            const std::vector<std::array<uint8_t, 3>>& colours) {
  ByteWriter w;
  w.bytes() = absl::StrFormat(
      "ply\nformat binary_little_endian 1.0\ncomment covplan\nelement vertex %d\n"
      "property float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n",
      points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    w.Put(points[i].x());
    w.Put(points[i].y());
    w.Put(points[i].z());
    const auto c = i < colours.size() ? colours[i] : std::array<uint8_t, 3>{255, 255, 255};
    w.Put(c);
  }
  return std::move(w.bytes());
}

absl::Status WriteRoutePly(const std::string& path, const v1::Plan& plan) {
  return WriteFileAtomic(path, EncodeRoutePly(plan));
}

std::string EncodeRoutePly(const v1::Plan& plan) {
  const int route = plan.route_size(), markers = plan.viewpoints_size();
  ByteWriter w;
  w.bytes() = absl::StrFormat(
      "ply\nformat binary_little_endian 1.0\ncomment covplan route (%d points) and %d "
      "viewpoints\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\nelement edge %d\n"
      "property int vertex1\nproperty int vertex2\nend_header\n",
      route, markers, route + markers, std::max(0, route - 1));
  auto put = [&](const v1::Vec3& p, std::array<uint8_t, 3> c) {
    w.Put(static_cast<float>(p.x()));
    w.Put(static_cast<float>(p.y()));
    w.Put(static_cast<float>(p.z()));
    w.Put(c);
  };
  for (const auto& p : plan.route()) put(p, {90, 90, 90});
  for (const auto& v : plan.viewpoints()) put(v.position(), {255, 140, 0});
  for (int i = 0; i + 1 < route; ++i) {
    w.Put<int32_t>(i);
    w.Put<int32_t>(i + 1);
  }
  return std::move(w.bytes());
}

}  // namespace covplan
