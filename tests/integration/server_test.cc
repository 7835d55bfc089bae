// Integration tests of the service: the real covplan-server binary on a free loopback port,
// talked to with the real client library (client/remote), as the BIM backend would.
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <thread>

#include "absl/strings/str_format.h"
#include "client/remote/remote_client.h"
#include "core/model/building_generator.h"
#include "core/model/model_bundle.h"
#include "core/model/profile_loader.h"
#include "core/plan/plan_builder.h"
#include "core/plan/plan_options.h"
#include "covplan/v1/service.pb.h"
#include "tests/support/sample_plan.h"
#include "tests/support/server_process.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

namespace fs = std::filesystem;
using remote::RemoteClient;

const std::string kModel = testing_util::DataPath("artificial_building.obj");

v1::PlanOptions Options() {
  v1::PlanOptions o;
  o.mutable_start()->set_x(1.5);
  o.mutable_start()->set_y(1.5);
  o.set_seed(3);
  o.set_selector("greedy");  // the service, not the selection, is under test
  return o;
}

v1::Model UploadReady(RemoteClient& client, const std::string& project) {
  auto m = client.Upload(project, kModel);
  EXPECT_TRUE(m.ok()) << m.status();
  auto ready = client.WaitForModel(m->name(), 120);
  EXPECT_TRUE(ready.ok()) << ready.status();
  EXPECT_EQ(ready->state(), v1::Model::READY) << ready->failure_reason();
  return *ready;
}

TEST(Server, UploadPlanWatchAndTheSamePlanAsLocally) {
  Server server(testing_util::FreshDir("srv_e2e"));
  RemoteClient client(server.address());
  const v1::Model model = UploadReady(client, "alpha");
  EXPECT_GT(model.stats().target_point_count(), 50000u);
  EXPECT_FALSE(model.version().empty());

  auto job = client.CreatePlanJob(model.name(), Options(), "req-1");
  ASSERT_TRUE(job.ok()) << job.status();
  std::vector<v1::Job::State> states;
  double last_fraction = -1;
  bool monotonic = true;
  auto done = client.Watch(
      job->name(),
      [&](const v1::Job& j) {
        states.push_back(j.state());
        monotonic &= j.fraction_done() >= last_fraction;
        last_fraction = j.fraction_done();
      },
      120);
  ASSERT_TRUE(done.ok()) << done.status();
  EXPECT_EQ(done->state(), v1::Job::SUCCEEDED) << done->error();
  EXPECT_GE(states.size(), 3u) << "the current state, then progress, then the end";
  EXPECT_TRUE(monotonic);
  EXPECT_GT(done->metrics().viewpoint_count(), 0u);
  // A retry with the same request id is the same job.
  auto again = client.CreatePlanJob(model.name(), Options(), "req-1");
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->name(), job->name());

  auto remote_plan = client.GetPlan(job->name());
  ASSERT_TRUE(remote_plan.ok()) << remote_plan.status();
  // The same request locally.
  v1::ConversionParams params;
  *params.mutable_robot() = *LoadRobotProfile("spot");
  Context ctx;
  auto bundle = ConvertModel(kModel, params, ctx);
  ASSERT_TRUE(bundle.ok());
  EXPECT_EQ(bundle->manifest.key(), model.version());
  auto request = ToPlanRequest(Options(), *bundle);
  ASSERT_TRUE(request.ok());
  request->project_id = "alpha";
  auto local = BuildPlan(*bundle, *request, ctx);
  ASSERT_TRUE(local.ok());
  v1::Plan a = *remote_plan, b = local->plan;
  for (v1::Plan* p : {&a, &b}) {
    p->mutable_metrics()->clear_stage_seconds();
    p->clear_warnings();
  }
  EXPECT_EQ(a.SerializeAsString(), b.SerializeAsString());
  // The files the local `covplan plan` writes, made by the server: PNG, PLY, JSON.
  auto files = client.GetPlanFiles(job->name());
  ASSERT_TRUE(files.ok()) << files.status();
  std::map<std::string, std::string> by_name(files->begin(), files->end());
  ASSERT_TRUE(by_name.count("plan.json") && by_name.count("route.ply") &&
              by_name.count("uncovered.ply") && by_name.count("plan_storey_0.png"));
  EXPECT_EQ(by_name["plan_storey_0.png"].substr(1, 3), "PNG");
  EXPECT_EQ(by_name["route.ply"].substr(0, 3), "ply");
}

// The mip selector and the mission-time objective through the service: the plan carries its
// lower bound, mission time and refinement rounds; a bad objective or rounds value is refused
// when the job is created.
TEST(Server, MipPlanWithTheMissionObjectiveCarriesItsCertificate) {
  Server server(testing_util::FreshDir("srv_mip"));
  RemoteClient client(server.address());
  const v1::Model model = UploadReady(client, "alpha");
  v1::PlanOptions o = Options();
  o.set_selector("mip");
  o.set_mip_time_limit_s(5);
  o.set_refinement_rounds(1);
  o.set_objective("mission_time");
  o.set_scan_time_s(120);
  auto job = client.CreatePlanJob(model.name(), o, "mip-1");
  ASSERT_TRUE(job.ok()) << job.status();
  auto done = client.Watch(job->name(), nullptr, 120);
  ASSERT_TRUE(done.ok()) << done.status();
  ASSERT_EQ(done->state(), v1::Job::SUCCEEDED) << done->error();
  auto plan = client.GetPlan(job->name());
  ASSERT_TRUE(plan.ok()) << plan.status();
  const auto& m = plan->metrics();
  EXPECT_GE(m.viewpoint_lower_bound(), 1u);
  EXPECT_LE(m.viewpoint_lower_bound(), m.viewpoint_count());
  EXPECT_GE(m.observable_coverage_ratio(), 0.99);
  EXPECT_NEAR(m.mission_time_s(), m.path_length_m() / 1.0 + 120.0 * m.viewpoint_count(), 1e-6);
  EXPECT_EQ(plan->request().selector(), "mip");
  EXPECT_EQ(plan->request().objective(), "mission_time");
  EXPECT_EQ(plan->request().refinement_rounds(), 1u);

  o.set_refinement_rounds(9);
  auto too_many = client.CreatePlanJob(model.name(), o, "mip-3");
  EXPECT_EQ(too_many.status().code(), absl::StatusCode::kInvalidArgument) << too_many.status();
  o.set_refinement_rounds(1);
  o.set_objective("fastest");
  auto bad = client.CreatePlanJob(model.name(), o, "mip-2");
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument) << bad.status();
  EXPECT_NE(std::string(bad.status().message()).find("mission_time"), std::string::npos)
      << bad.status();
}

// A BIM backend's upload: an IFC, targets by IFC class and storey name, planned without a start;
// the coverage per element comes back in the plan and as elements.csv.
TEST(Server, IfcTargetsByClassAndStoreyName) {
  COVPLAN_SHARED_MODEL_OR_SKIP(path, "duplex_apartment/Duplex_A_20110907.ifc");
  Server server(testing_util::FreshDir("srv_ifc"));
  RemoteClient client(server.address());
  v1::UploadHeader conversion;
  conversion.mutable_target()->add_ifc_classes("IfcWall");
  conversion.mutable_target()->add_storey_names("Level 1");
  auto m = client.Upload("bim", path, conversion);
  ASSERT_TRUE(m.ok()) << m.status();
  auto ready = client.WaitForModel(m->name(), 300);
  ASSERT_TRUE(ready.ok()) << ready.status();
  ASSERT_EQ(ready->state(), v1::Model::READY) << ready->failure_reason();
  v1::PlanOptions no_start;  // planned without a start
  no_start.set_selector("greedy");
  auto job = client.CreatePlanJob(ready->name(), no_start, "ifc-walls-level-1");
  ASSERT_TRUE(job.ok()) << job.status();
  auto done = client.Watch(
      job->name(), [](const v1::Job&) {}, 300);
  ASSERT_TRUE(done.ok()) << done.status();
  ASSERT_EQ(done->state(), v1::Job::SUCCEEDED) << done->error();
  auto plan = client.GetPlan(job->name());
  ASSERT_TRUE(plan.ok()) << plan.status();
  EXPECT_EQ(plan->frame_id(), "ifc_project");
  ASSERT_GT(plan->coverage().elements_size(), 5);
  for (const auto& e : plan->coverage().elements()) {
    EXPECT_TRUE(e.ifc_class() == "IfcWall" || e.ifc_class() == "IfcWallStandardCase")
        << e.ifc_class();
    EXPECT_EQ(e.storey(), "Level 1") << e.global_id();
  }
  EXPECT_GT(plan->metrics().observable_coverage_ratio(), 0.9);
  auto files = client.GetPlanFiles(job->name());
  ASSERT_TRUE(files.ok()) << files.status();
  std::map<std::string, std::string> by_name(files->begin(), files->end());
  ASSERT_TRUE(by_name.count("elements.csv") && by_name.count("elements.json"));
  EXPECT_NE(by_name["elements.csv"].find("IfcWallStandardCase"), std::string::npos);
  // elements.json is {"elements": [...]} alone, and reads back as the plan's elements.
  v1::CoverageReport elements;
  ASSERT_TRUE(
      google::protobuf::util::JsonStringToMessage(by_name["elements.json"], &elements).ok());
  EXPECT_EQ(elements.elements_size(), plan->coverage().elements_size());
  EXPECT_GT(elements.elements_size(), 0);
  EXPECT_EQ(by_name["elements.json"].find("\"storeys\""), std::string::npos);
  EXPECT_EQ(by_name["elements.json"].find("\"target_area_m2\""), std::string::npos);

  // A class the model does not have: the model fails, saying which classes it has.
  v1::UploadHeader bad;
  bad.mutable_target()->add_ifc_classes("IfcCurtainWall");
  auto failed = client.Upload("bim", path, bad);
  ASSERT_TRUE(failed.ok()) << failed.status();
  auto reason = client.WaitForModel(failed->name(), 300);
  ASSERT_TRUE(reason.ok());
  EXPECT_EQ(reason->state(), v1::Model::FAILED);
  EXPECT_NE(reason->failure_reason().find("IfcWallStandardCase"), std::string::npos)
      << reason->failure_reason();
}

TEST(Server, ErrorsProjectsAndBadUploads) {
  Server server(testing_util::FreshDir("srv_errors"));
  RemoteClient client(server.address());
  const v1::Model model = UploadReady(client, "alpha");
  // Unknown things are NOT_FOUND, wrong states FAILED_PRECONDITION, bad input INVALID_ARGUMENT.
  EXPECT_EQ(client.GetJob("projects/alpha/jobs/nope").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(client.GetPlan("projects/alpha/jobs/nope").status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(client.CreatePlanJob("projects/alpha/models/nope", Options()).status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(client.CreatePlanJob("not-a-name", Options()).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(client.Upload("bad project!", kModel).status().code(),
            absl::StatusCode::kInvalidArgument);
  // Bad options are refused when the job is created, not queued to fail later.
  v1::PlanOptions bad = Options();
  bad.set_selector("best");
  auto refused = client.CreatePlanJob(model.name(), bad);
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(refused.status().message().find("selector"), std::string::npos) << refused.status();
  EXPECT_TRUE(client.ListJobs("alpha")->empty()) << "nothing was queued";

  // Projects are isolated.
  const std::string dir = testing_util::FreshDir("srv_garbage");
  testing_util::WriteText(dir + "/garbage.ply", "this is not a ply file at all\n");
  auto garbage = client.Upload("beta", dir + "/garbage.ply");
  ASSERT_TRUE(garbage.ok()) << garbage.status();
  auto models_a = client.ListModels("alpha");
  auto models_b = client.ListModels("beta");
  ASSERT_TRUE(models_a.ok() && models_b.ok());
  ASSERT_EQ(models_a->size(), 1u);
  ASSERT_EQ(models_b->size(), 1u);
  EXPECT_EQ((*models_b)[0].name(), garbage->name());
  auto jobs_b = client.ListJobs("beta");
  ASSERT_TRUE(jobs_b.ok());
  EXPECT_TRUE(jobs_b->empty());
  // A garbage upload fails with the importer's reason, and the server keeps serving.
  auto converted = client.WaitForModel(garbage->name(), 60);
  ASSERT_TRUE(converted.ok());
  EXPECT_EQ(converted->state(), v1::Model::FAILED);
  EXPECT_NE(converted->failure_reason().find("cannot read model"), std::string::npos)
      << converted->failure_reason();
  EXPECT_EQ(client.CreatePlanJob(garbage->name(), Options()).status().code(),
            absl::StatusCode::kFailedPrecondition);
  auto serving = client.Serving();
  ASSERT_TRUE(serving.ok());
  EXPECT_TRUE(*serving);
  EXPECT_TRUE(client.DeleteModel(garbage->name()).ok());
  EXPECT_EQ(client.GetModel(garbage->name()).status().code(), absl::StatusCode::kNotFound);
}

TEST(Server, SweepComputesTheRewardOncePerCandidateSetup) {
  Server server(testing_util::FreshDir("srv_sweep"));
  RemoteClient client(server.address());
  const v1::Model model = UploadReady(client, "alpha");
  v1::SweepAxes axes;
  for (uint32_t r : {100u, 150u, 200u}) axes.add_min_reward(r);
  axes.add_selector("greedy");
  axes.add_selector("greedy_no_redundancy");
  auto job = client.CreateSweep(model.name(), Options(), axes);
  ASSERT_TRUE(job.ok()) << job.status();
  auto done = client.Watch(job->name(), nullptr, 120);
  ASSERT_TRUE(done.ok());
  ASSERT_EQ(done->state(), v1::Job::SUCCEEDED) << done->error();
  const auto& table = done->sweep_result();
  ASSERT_EQ(table.rows_size(), 6);
  EXPECT_EQ(table.reward_computations(), 1u);
  for (const auto& row : table.rows()) {
    EXPECT_TRUE(row.error().empty()) << row.error();
    EXPECT_GT(row.viewpoint_count(), 0u);
    EXPECT_GT(row.path_length_m(), 0.0);
  }
  // A higher minimum reward never selects more viewpoints (same selector).
  EXPECT_GE(table.rows(0).viewpoint_count(), table.rows(2).viewpoint_count());  // greedy 100, 200
  // Each row equals the plan of its options run alone.
  auto single = client.CreatePlanJob(model.name(), table.rows(2).options());
  ASSERT_TRUE(single.ok());
  auto single_done = client.Watch(single->name(), nullptr, 120);
  ASSERT_TRUE(single_done.ok());
  EXPECT_EQ(single_done->metrics().viewpoint_count(), table.rows(2).viewpoint_count());
  EXPECT_NEAR(single_done->metrics().path_length_m(), table.rows(2).path_length_m(), 1e-9);
  EXPECT_EQ(client.GetPlan(job->name()).status().code(), absl::StatusCode::kFailedPrecondition);
}

// A slow job: many candidates (0.25 m spacing) so it is still running when we act on it.
v1::PlanOptions Slow() {
  v1::PlanOptions o = Options();
  o.set_candidate_spacing_m(0.25);
  return o;
}

TEST(Server, CancelQueueLimitAndRestartAfterKill) {
  const std::string data = testing_util::FreshDir("srv_restart");
  std::string finished_job, model_name;
  {
    Server server(data, {"--workers", "1", "--queue", "1"});
    RemoteClient client(server.address());
    model_name = UploadReady(client, "alpha").name();
    auto quick = client.CreatePlanJob(model_name, Options());
    ASSERT_TRUE(quick.ok());
    ASSERT_EQ(client.Watch(quick->name(), nullptr, 60)->state(), v1::Job::SUCCEEDED);
    finished_job = quick->name();

    // One job running, one waiting: the next one is refused.
    auto running = client.CreatePlanJob(model_name, Slow());
    ASSERT_TRUE(running.ok());
    for (int i = 0; i < 100 && client.GetJob(running->name())->state() != v1::Job::RUNNING; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    auto waiting = client.CreatePlanJob(model_name, Slow());
    ASSERT_TRUE(waiting.ok()) << waiting.status();
    EXPECT_EQ(client.CreatePlanJob(model_name, Slow()).status().code(),
              absl::StatusCode::kResourceExhausted);
    // Cancelling the running job ends it CANCELLED (the latency: Hardening.CancelAndSigterm).
    ASSERT_TRUE(client.CancelJob(running->name()).ok());
    auto cancelled = client.Watch(running->name(), nullptr, 10);
    ASSERT_TRUE(cancelled.ok());
    EXPECT_EQ(cancelled->state(), v1::Job::CANCELLED);
    // The waiting one starts; kill -9 the server while it runs.
    for (int i = 0; i < 100 && client.GetJob(waiting->name())->state() != v1::Job::RUNNING; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    server.Stop(SIGKILL);
    // Restart on the same data: the finished plan is intact, the interrupted job FAILED.
    Server again(data);
    RemoteClient c2(again.address());
    auto plan = c2.GetPlan(finished_job);
    ASSERT_TRUE(plan.ok()) << plan.status();
    EXPECT_GT(plan->viewpoints_size(), 0);
    auto interrupted = c2.GetJob(waiting->name());
    ASSERT_TRUE(interrupted.ok());
    EXPECT_EQ(interrupted->state(), v1::Job::FAILED);
    EXPECT_NE(interrupted->error().find("server restarted"), std::string::npos);
    EXPECT_EQ(c2.GetModel(model_name)->state(), v1::Model::READY);
    // SIGTERM: a clean exit.
    again.Stop(SIGTERM);
    EXPECT_TRUE(WIFEXITED(again.exit_status()) && WEXITSTATUS(again.exit_status()) == 0);
  }
}

// kill -9 while a model converts and while a sweep runs: after the restart the finished plan is
// byte for byte the same, the conversion is run again to READY (its upload is on disk), the
// sweep is FAILED with the reason, and a client that saw UNAVAILABLE during the outage
// succeeds with the same connection once the server is back.
TEST(Server, KillDuringConversionAndSweep) {
  const std::string data = testing_util::FreshDir("srv_kill_more");
  Server server(data, {"--workers", "1"});
  RemoteClient client(server.address(), 5);
  const v1::Model model = UploadReady(client, "alpha");
  auto job = client.CreatePlanJob(model.name(), Options());
  ASSERT_TRUE(job.ok());
  ASSERT_EQ(client.Watch(job->name(), nullptr, 60)->state(), v1::Job::SUCCEEDED);
  const std::string plan_before = client.GetPlan(job->name())->SerializeAsString();

  // A sweep (several plans) running, and a bigger building converting.
  v1::SweepAxes axes;
  for (double spacing : {0.3, 0.35, 0.4, 0.45}) axes.add_candidate_spacing_m(spacing);
  auto sweep = client.CreateSweep(model.name(), Options(), axes);
  ASSERT_TRUE(sweep.ok()) << sweep.status();
  StoreyBuildingOptions big;
  big.storeys = 2;
  big.width_m = 40;
  big.depth_m = 30;
  const std::string big_path = testing_util::FreshDir("srv_kill_big") + "/big.obj";
  ASSERT_TRUE(WriteObj(GenerateStoreyBuilding(big), big_path).ok());
  auto converting = client.Upload("alpha", big_path);
  ASSERT_TRUE(converting.ok()) << converting.status();
  bool both_running = false;
  for (int i = 0; i < 500 && !both_running; ++i) {
    both_running = client.GetJob(sweep->name())->state() == v1::Job::RUNNING &&
                   client.GetModel(converting->name())->state() == v1::Model::CONVERTING;
    if (!both_running) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(both_running) << "the sweep should run while the big model converts";
  server.Stop(SIGKILL);
  EXPECT_EQ(client.GetJob(job->name()).status().code(), absl::StatusCode::kUnavailable);

  server.Start();  // the same port and data folder
  auto plan_after = client.GetPlan(job->name());
  ASSERT_TRUE(plan_after.ok()) << plan_after.status();
  EXPECT_EQ(plan_after->SerializeAsString(), plan_before) << "the finished plan is intact";
  auto interrupted = client.GetJob(sweep->name());
  ASSERT_TRUE(interrupted.ok());
  EXPECT_EQ(interrupted->state(), v1::Job::FAILED);
  EXPECT_NE(interrupted->error().find("server restarted"), std::string::npos);
  auto reconverted = client.WaitForModel(converting->name(), 300);
  ASSERT_TRUE(reconverted.ok());
  EXPECT_EQ(reconverted->state(), v1::Model::READY) << reconverted->failure_reason();
  EXPECT_EQ(client.GetModel(model.name())->state(), v1::Model::READY);
}

// A full disk (every file capped at 256 KiB, as a full volume would refuse to grow them): an
// upload and a conversion fail with a clear reason, what was stored stays readable, the server
// keeps serving, and once there is room again (the cap lifted) the same requests succeed.
TEST(Server, FullDiskFailsRequestsClearlyAndTheServerStaysUp) {
  const std::string data = testing_util::FreshDir("srv_full_disk");
  Server server(data, {}, "", 256 << 10);
  RemoteClient client(server.address(), 30);
  // The artificial building's upload (8 KB) fits; its bundle (9 MB of files) does not.
  auto model = client.Upload("alpha", kModel);
  ASSERT_TRUE(model.ok()) << model.status();
  auto converted = client.WaitForModel(model->name(), 120);
  ASSERT_TRUE(converted.ok()) << converted.status();
  EXPECT_EQ(converted->state(), v1::Model::FAILED);
  EXPECT_FALSE(converted->failure_reason().empty());
  std::printf("conversion on a full disk: %s\n", converted->failure_reason().c_str());
  // A bigger upload cannot be written at all.
  const std::string big = testing_util::FreshDir("srv_full_disk_big") + "/big.obj";
  std::string grid;  // a 120 x 120 floor grid, ~700 KB of OBJ
  for (int y = 0; y <= 120; ++y) {
    for (int x = 0; x <= 120; ++x) grid += absl::StrFormat("v %d %d 0\n", x, y);
  }
  for (int y = 0; y < 120; ++y) {
    for (int x = 0; x < 120; ++x) {
      const int a = y * 121 + x + 1;
      grid += absl::StrFormat("f %d %d %d\nf %d %d %d\n", a, a + 1, a + 122, a, a + 122, a + 121);
    }
  }
  testing_util::WriteText(big, grid);
  ASSERT_GT(fs::file_size(big), 256u << 10);
  auto refused = client.Upload("alpha", big);
  EXPECT_FALSE(refused.ok());
  std::printf("upload on a full disk: %s\n", refused.status().ToString().c_str());
  auto serving = client.Serving();
  ASSERT_TRUE(serving.ok() && *serving) << "the server stays up";
  EXPECT_TRUE(client.GetModel(model->name()).ok()) << "what was stored is still there";

  // Room again: lift the cap on the running server.
  const rlimit unlimited{RLIM_INFINITY, RLIM_INFINITY};
  ASSERT_EQ(prlimit(server.pid(), RLIMIT_FSIZE, &unlimited, nullptr), 0);
  auto again = client.Upload("alpha", kModel);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(client.WaitForModel(again->name(), 120)->state(), v1::Model::READY);
}

// Makes a folder tree immutable (chattr +i on everything but symlinks, which have no flags: no
// new entries, no writes, even through open files and even for root) and mutable again when it goes
// out of scope: a data directory gone read-only under a running server, as after ext4 remounts
// itself read-only on a disk error.
class ImmutableTree {
 public:
  explicit ImmutableTree(std::string dir) : dir_(std::move(dir)) {
    ok_ =
        std::system(("find " + dir_ + " ! -type l -exec chattr +i {} + 2>/dev/null").c_str()) == 0;
  }
  ~ImmutableTree() { Release(); }
  void Release() {
    if (ok_) std::system(("find " + dir_ + " ! -type l -exec chattr -i {} +").c_str());
    ok_ = false;
  }
  bool ok() const { return ok_; }

 private:
  std::string dir_;
  bool ok_ = false;
};

// A fresh folder even after a run that was killed while its tree was immutable.
std::string FreshMutableDir(const std::string& name) {
  const std::string dir = std::string(COVPLAN_TEST_TMP_DIR) + "/covplan_" + name;
  std::system(("chattr -R -i " + dir + " 2>/dev/null").c_str());
  return testing_util::FreshDir(name);
}

TEST(Server, ReadOnlyDataDirFailsWritesClearlyAndTheServerStaysUp) {
  const std::string data = FreshMutableDir("srv_read_only");
  Server server(data);
  RemoteClient client(server.address(), 30);
  auto planned = PlanSampleBuilding(client, "alpha");
  ASSERT_TRUE(planned.ok()) << planned.status();
  const v1::Model& model = planned->model;
  const std::string& job = planned->job;
  const v1::PlanOptions options = SampleOptions();

  ImmutableTree read_only(data);
  if (!read_only.ok()) GTEST_SKIP() << "chattr +i is not permitted here (a container?)";
  // What is stored can still be read.
  EXPECT_TRUE(client.GetModel(model.name()).ok());
  auto plan = client.GetPlan(job);
  ASSERT_TRUE(plan.ok()) << plan.status();
  EXPECT_GT(plan->viewpoints_size(), 0);
  // What needs the disk fails, with a status that says so.
  auto upload = client.Upload("alpha", kModel);
  EXPECT_EQ(upload.status().code(), absl::StatusCode::kUnavailable) << upload.status();
  EXPECT_NE(upload.status().message().find("cannot write"), std::string::npos) << upload.status();
  std::printf("upload on a read-only data dir: %s\n", upload.status().ToString().c_str());
  auto second = client.CreatePlanJob(model.name(), options);
  EXPECT_EQ(second.status().code(), absl::StatusCode::kUnavailable) << second.status();
  EXPECT_NE(second.status().message().find("data directory cannot be written"), std::string::npos)
      << second.status();
  std::printf("plan on a read-only data dir: %s\n", second.status().ToString().c_str());
  auto serving = client.Serving();
  ASSERT_TRUE(serving.ok() && *serving) << "the server stays up";

  // Writable again: the same requests go through, nothing was lost.
  read_only.Release();
  auto again = client.Upload("alpha", kModel);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(client.WaitForModel(again->name(), 120)->state(), v1::Model::READY);
  auto third = client.CreatePlanJob(model.name(), options);
  ASSERT_TRUE(third.ok()) << third.status();
  EXPECT_EQ(client.Watch(third->name(), nullptr, 120)->state(), v1::Job::SUCCEEDED);
  EXPECT_TRUE(client.GetPlan(job).ok());
}

TEST(Server, ReadOnlyDataDirAtStartIsSaidClearly) {
  const std::string data = FreshMutableDir("srv_read_only_start");
  ImmutableTree read_only(data);
  if (!read_only.ok()) GTEST_SKIP() << "chattr +i is not permitted here (a container?)";
  const std::string cmd = std::string(COVPLAN_SERVER_BIN) +
                          " --insecure-no-auth --listen 127.0.0.1:0 --data-dir " + data + " 2>&1";
  const testing_util::CommandResult r = testing_util::RunCommand(cmd);
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("is not writable"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace covplan
