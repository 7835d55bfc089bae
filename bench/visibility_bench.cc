// visibility_bench: throughput of the occlusion test and of the whole reward stage (paper
// §III-C; the paper's reward stage took 43.8 s on the 183 m² building, 75.3 s on the real one).
//
//   covplan_visibility_bench [--spacing M] MODEL...
//
// For each model: converts it (no cache), generates candidates (default spacing 0.6 m, start
// = DefaultStart), collects every (sensor, target) pair that reaches the occlusion test, and
// traces those same rays four ways on one thread: raw Embree rtcOccluded1 on a scene of its
// own, our RayScene::Occluded per ray, our coherent stream RayScene::OccludedFrom per
// candidate; then times ComputeRewards with 1 thread and with all threads.
#include <embree3/rtcore.h>
#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "core/model/model_bundle.h"
#include "core/model/profile_loader.h"
#include "core/viewpoints/viewpoint_stage.h"

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

struct Rays {
  std::vector<Eigen::Vector3f> origins, targets;
  std::vector<size_t> candidate_begin;  // rays of candidate c: [begin[c], begin[c + 1])
};

size_t RawEmbree(const covplan::TriangleMesh& mesh, const Rays& rays) {
  RTCDevice device = rtcNewDevice(nullptr);
  RTCScene scene = rtcNewScene(device);
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.vertices.size()));
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), mesh.triangles.size()));
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    for (int k = 0; k < 3; ++k) v[3 * i + k] = mesh.vertices[i][k];
  }
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) idx[3 * t + k] = mesh.triangles[t][k];
  }
  rtcCommitGeometry(g);
  rtcAttachGeometry(scene, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(scene);
  size_t blocked = 0;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  for (size_t i = 0; i < rays.targets.size(); ++i) {
    const Eigen::Vector3f d = rays.targets[i] - rays.origins[i];
    const float len = d.norm();
    RTCRay r{};
    r.org_x = rays.origins[i].x();
    r.org_y = rays.origins[i].y();
    r.org_z = rays.origins[i].z();
    r.dir_x = d.x() / len;
    r.dir_y = d.y() / len;
    r.dir_z = d.z() / len;
    r.tnear = 0;
    r.tfar = len - 0.02f;
    r.mask = 0xFFFFFFFFu;
    rtcOccluded1(scene, &ctx, &r);
    blocked += r.tfar < 0;
  }
  rtcReleaseScene(scene);
  rtcReleaseDevice(device);
  return blocked;
}

}  // namespace

int main(int argc, char** argv) {
  double spacing = 0.6;
  std::vector<std::string> models;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--spacing" && i + 1 < argc) {
      spacing = std::atof(argv[++i]);
    } else {
      models.push_back(a);
    }
  }
  if (models.empty()) {
    std::fprintf(stderr, "usage: %s [--spacing M] MODEL...\n", argv[0]);
    return 2;
  }
  std::printf("covplan_visibility_bench: robot spot, sensor vlp16, spacing %.2f m\n", spacing);
  std::printf("%-26s %6s %10s | %9s %9s %9s  Mrays/s | %7s %7s  reward s (1 thread, all)\n",
              "model", "cands", "rays", "raw", "ours_1", "stream", "ratio", "");
  for (const auto& model : models) {
    covplan::v1::ConversionParams params;
    *params.mutable_robot() = *covplan::LoadRobotProfile("spot");
    covplan::Context ctx;
    auto bundle = covplan::ConvertModel(model, params, ctx);
    if (!bundle.ok()) {
      std::fprintf(stderr, "%s: %s\n", model.c_str(),
                   std::string(bundle.status().message()).c_str());
      return 1;
    }
    covplan::ViewpointRequest request;
    request.sensor = *covplan::LoadSensorProfile("vlp16");
    request.candidates.spacing_m = spacing;
    // The pairs that reach the occlusion test: the chain without its last check.
    covplan::ViewpointRequest pre = request;
    pre.visibility.checks.pop_back();
    pre.selection.min_reward = 1u << 30;  // selection is not measured here
    auto pre_result = covplan::ComputeViewpoints(*bundle, pre, ctx);
    if (!pre_result.ok()) return 1;
    Rays rays;
    const auto& cands = pre_result->candidates.candidates;
    for (size_t c = 0; c < cands.size(); ++c) {
      rays.candidate_begin.push_back(rays.targets.size());
      for (uint32_t t : pre_result->rewards.visible[c]) {
        rays.origins.push_back(cands[c].sensor.position);
        rays.targets.push_back(bundle->targets[t].position);
      }
    }
    rays.candidate_begin.push_back(rays.targets.size());
    const double n = static_cast<double>(rays.targets.size());

    double raw_s = 0, ours_s = 0, stream_s = 0, reward_1 = 0, reward_all = 0;
    request.start = pre_result->candidates.start.position;
    {
      tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
      auto t0 = Clock::now();
      const size_t raw_blocked = RawEmbree(bundle->mesh, rays);
      raw_s = Since(t0);
      t0 = Clock::now();
      size_t ours_blocked = 0;
      for (size_t i = 0; i < rays.targets.size(); ++i) {
        ours_blocked += bundle->rays->Occluded(rays.origins[i], rays.targets[i], 0.02f);
      }
      ours_s = Since(t0);
      t0 = Clock::now();
      size_t stream_blocked = 0;
      std::vector<uint8_t> occluded;
      for (size_t c = 0; c + 1 < rays.candidate_begin.size(); ++c) {
        const size_t b = rays.candidate_begin[c], e = rays.candidate_begin[c + 1];
        occluded.resize(e - b);
        bundle->rays->OccludedFrom(rays.origins[b], rays.targets.data() + b, e - b, 0.02f,
                                   occluded.data());
        for (uint8_t o : occluded) stream_blocked += o;
      }
      stream_s = Since(t0);
      if (raw_blocked != ours_blocked) {
        std::fprintf(stderr, "warning: raw %zu vs ours %zu blocked, stream %zu\n", raw_blocked,
                     ours_blocked, stream_blocked);
      }
      covplan::Context ctx_1;
      auto r1 = covplan::ComputeViewpoints(*bundle, request, ctx_1);
      reward_1 = ctx_1.Seconds("reward");
    }
    {
      covplan::Context ctx_all;  // no thread limit: all cores
      auto r2 = covplan::ComputeViewpoints(*bundle, request, ctx_all);
      reward_all = ctx_all.Seconds("reward");
    }
    std::printf(
        "%-26.26s %6zu %10.0f | %9.2f %9.2f %9.2f          | %6.0f%% %6.0f%%  %8.2f %8.2f\n",
        std::filesystem::path(model).filename().c_str(), cands.size(), n, n / raw_s / 1e6,
        n / ours_s / 1e6, n / stream_s / 1e6, 100 * raw_s / ours_s, 100 * raw_s / stream_s,
        reward_1, reward_all);
    std::fflush(stdout);
  }
  return 0;
}
