// visibility_bench: throughput of the occlusion test and of the whole reward stage (paper
// §III-C; the paper's reward stage took 43.8 s on the 183 m² building, 75.3 s on the real one),
// on Google Benchmark.
//
//   covplan_visibility_bench [--spacing M] MODEL... [--benchmark_filter=...] [--benchmark_...]
//
// For each model: converts it (no cache), generates candidates (default spacing 0.6 m, start
// = DefaultStart) and collects every (sensor, target) pair that reaches the occlusion test.
// Then, per model, on one thread: raw/<model> traces those rays with rtcOccluded1 on an Embree
// scene of its own, ours/<model> with RayScene::Occluded per ray, stream/<model> with the
// coherent RayScene::OccludedFrom per candidate (items_per_second: rays per second); and
// reward_1_thread/<model> and reward_all_threads/<model> time ComputeViewpoints' reward stage.
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <tbb/global_control.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/model/model_bundle.h"
#include "core/model/profile_loader.h"
#include "core/viewpoints/viewpoint_stage.h"

namespace {

struct Rays {
  std::vector<Eigen::Vector3f> origins, targets;
  std::vector<size_t> candidate_begin;  // rays of candidate c: [begin[c], begin[c + 1])
};

// One model's bundle, its occlusion rays and the request whose reward stage is timed.
struct Model {
  std::string name;
  covplan::ModelBundle bundle;
  Rays rays;
  covplan::ViewpointRequest request;
};

// An Embree scene of the mesh alone, as Embree's own tutorials build one.
class RawScene {
 public:
  explicit RawScene(const covplan::TriangleMesh& mesh) {
    device_ = rtcNewDevice(nullptr);
    scene_ = rtcNewScene(device_);
    RTCGeometry g = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.vertices.size()));
    auto* idx = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                mesh.triangles.size()));
    for (size_t i = 0; i < mesh.vertices.size(); ++i) {
      for (int k = 0; k < 3; ++k) v[3 * i + k] = mesh.vertices[i][k];
    }
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      for (int k = 0; k < 3; ++k) idx[3 * t + k] = mesh.triangles[t][k];
    }
    rtcCommitGeometry(g);
    rtcAttachGeometry(scene_, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(scene_);
  }
  ~RawScene() {
    rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
  }
  size_t Blocked(const Rays& rays) const {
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
      r.mask = 0xFFFFFFFFu;  // Embree 3.13 tests no geometry with a zero mask
      rtcOccluded1(scene_, &ctx, &r);
      blocked += r.tfar < 0;
    }
    return blocked;
  }

 private:
  RTCDevice device_;
  RTCScene scene_;
};

size_t OursBlocked(const Model& m) {
  size_t blocked = 0;
  for (size_t i = 0; i < m.rays.targets.size(); ++i) {
    blocked += m.bundle.rays->Occluded(m.rays.origins[i], m.rays.targets[i], 0.02f);
  }
  return blocked;
}

size_t StreamBlocked(const Model& m) {
  size_t blocked = 0;
  std::vector<uint8_t> occluded;
  const auto& begin = m.rays.candidate_begin;
  for (size_t c = 0; c + 1 < begin.size(); ++c) {
    occluded.resize(begin[c + 1] - begin[c]);
    m.bundle.rays->OccludedFrom(m.rays.origins[begin[c]], m.rays.targets.data() + begin[c],
                                occluded.size(), 0.02f, occluded.data());
    for (uint8_t o : occluded) blocked += o;
  }
  return blocked;
}

void Rates(benchmark::State& state, const Model& m) {
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) *
                          static_cast<int64_t>(m.rays.targets.size()));
  state.counters["rays"] = static_cast<double>(m.rays.targets.size());
  state.counters["candidates"] = static_cast<double>(m.rays.candidate_begin.size() - 1);
}

void BM_Raw(benchmark::State& state, const Model* m) {
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  const RawScene scene(m->bundle.mesh);
  for (auto _ : state) benchmark::DoNotOptimize(scene.Blocked(m->rays));
  Rates(state, *m);
}

void BM_Ours(benchmark::State& state, const Model* m) {
  for (auto _ : state) benchmark::DoNotOptimize(OursBlocked(*m));
  Rates(state, *m);
}

void BM_Stream(benchmark::State& state, const Model* m) {
  for (auto _ : state) benchmark::DoNotOptimize(StreamBlocked(*m));
  Rates(state, *m);
}

// The reward stage's seconds as the iteration time (the rest of ComputeViewpoints is not).
void BM_Reward(benchmark::State& state, const Model* m, int threads) {
  std::unique_ptr<tbb::global_control> limit;
  if (threads > 0) {
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                  threads);
  }
  for (auto _ : state) {
    covplan::Context ctx;
    auto result = covplan::ComputeViewpoints(m->bundle, m->request, ctx);
    if (!result.ok()) {
      state.SkipWithError(std::string(result.status().message()).c_str());
      return;
    }
    state.SetIterationTime(ctx.Seconds("reward"));
  }
}

// Converts the model and collects its occlusion rays; null (with a message) on failure.
std::unique_ptr<Model> Prepare(const std::string& path, double spacing) {
  auto m = std::make_unique<Model>();
  m->name = std::filesystem::path(path).filename().string();
  covplan::v1::ConversionParams params;
  *params.mutable_robot() = *covplan::LoadRobotProfile("spot");
  covplan::Context ctx;
  auto bundle = covplan::ConvertModel(path, params, ctx);
  if (!bundle.ok()) {
    std::fprintf(stderr, "%s: %s\n", path.c_str(), std::string(bundle.status().message()).c_str());
    return nullptr;
  }
  m->bundle = *std::move(bundle);
  m->request.sensor = *covplan::LoadSensorProfile("vlp16");
  m->request.candidates.spacing_m = spacing;
  // The pairs that reach the occlusion test: the chain without its last check.
  covplan::ViewpointRequest pre = m->request;
  pre.visibility.checks.pop_back();
  pre.selection.min_reward = 1u << 30;  // selection is not measured here
  auto pre_result = covplan::ComputeViewpoints(m->bundle, pre, ctx);
  if (!pre_result.ok()) {
    std::fprintf(stderr, "%s: %s\n", path.c_str(),
                 std::string(pre_result.status().message()).c_str());
    return nullptr;
  }
  const auto& cands = pre_result->candidates.candidates;
  for (size_t c = 0; c < cands.size(); ++c) {
    m->rays.candidate_begin.push_back(m->rays.targets.size());
    for (uint32_t t : pre_result->rewards.visible[c]) {
      m->rays.origins.push_back(cands[c].sensor.position);
      m->rays.targets.push_back(m->bundle.targets[t].position);
    }
  }
  m->rays.candidate_begin.push_back(m->rays.targets.size());
  m->request.start = pre_result->candidates.start.position;
  // The three tracers must agree before their speeds mean anything.
  const size_t raw = RawScene(m->bundle.mesh).Blocked(m->rays), ours = OursBlocked(*m),
               stream = StreamBlocked(*m);
  if (raw != ours || ours != stream) {
    std::fprintf(stderr, "warning: %s: raw %zu vs ours %zu vs stream %zu blocked\n",
                 m->name.c_str(), raw, ours, stream);
  }
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);  // takes the --benchmark_* flags out of argv
  double spacing = 0.6;
  std::vector<std::string> paths;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--spacing" && i + 1 < argc) {
      spacing = std::atof(argv[++i]);
    } else {
      paths.push_back(a);
    }
  }
  if (paths.empty()) {
    std::fprintf(stderr, "usage: %s [--spacing M] MODEL... [--benchmark_...]\n", argv[0]);
    return 2;
  }
  std::vector<std::unique_ptr<Model>> models;
  for (const auto& path : paths) {
    auto m = Prepare(path, spacing);
    if (m == nullptr) return 1;
    const Model* model = models.emplace_back(std::move(m)).get();
    const std::string& n = model->name;
    benchmark::RegisterBenchmark(("raw/" + n).c_str(), BM_Raw, model)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("ours/" + n).c_str(), BM_Ours, model)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("stream/" + n).c_str(), BM_Stream, model)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("reward_1_thread/" + n).c_str(), BM_Reward, model, 1)
        ->UseManualTime()
        ->Iterations(1)
        ->Unit(benchmark::kSecond);
    benchmark::RegisterBenchmark(("reward_all_threads/" + n).c_str(), BM_Reward, model, 0)
        ->UseManualTime()
        ->Iterations(1)
        ->Unit(benchmark::kSecond);
  }
  benchmark::AddCustomContext("robot", "spot");
  benchmark::AddCustomContext("sensor", "vlp16");
  benchmark::AddCustomContext("candidate_spacing_m", std::to_string(spacing));
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
