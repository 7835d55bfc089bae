// The red team's findings (issue 25) against the real server: each test names its item.
// The malformed-request rows of the same findings are in malformed_requests_test.cc.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <thread>

#include "absl/strings/str_cat.h"
#include "client/remote/remote_client.h"
#include "client/robot/robot_session.h"
#include "core/util/utf8.h"
#include "covplan/v1/service.grpc.pb.h"
#include "tests/support/server_process.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

using remote::RemoteClient;
using Clock = std::chrono::steady_clock;

const std::string kModel = testing_util::DataPath("artificial_building.obj");

double SecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

v1::PlanOptions Options(double spacing_m = 0) {
  v1::PlanOptions o;
  o.mutable_start()->set_x(1.5);
  o.mutable_start()->set_y(1.5);
  if (spacing_m > 0) o.set_candidate_spacing_m(spacing_m);
  o.set_selector("greedy");  // the service, not the selection, is under test
  return o;
}

v1::Model UploadReady(RemoteClient& client, const std::string& project) {
  auto m = client.Upload(project, kModel);
  EXPECT_TRUE(m.ok()) << m.status();
  auto ready = client.WaitForModel(m->name(), 120);
  EXPECT_TRUE(ready.ok() && ready->state() == v1::Model::READY);
  return *ready;
}

// Converter processes of the server whose data folder is `data` (their command line names
// its bundle cache).
int Converters(const std::string& data) {
  int n = 0;
  for (const auto& p : std::filesystem::directory_iterator("/proc")) {
    const std::string cmdline = ReadAll(p.path().string() + "/cmdline");
    n += cmdline.find("convert") != std::string::npos &&
         cmdline.find(data + "/bundles") != std::string::npos;
  }
  return n;
}

// Uploads `path` (a conversion of seconds, like Office_A's 15 s) to the server on `data` and
// returns once its converter process runs.
absl::StatusOr<v1::Model> UploadConverting(RemoteClient& client, const std::string& path,
                                           const std::string& data) {
  auto m = client.Upload("p", path);
  if (!m.ok()) return m.status();
  for (int i = 0; i < 500 && Converters(data) == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (Converters(data) == 0) {
    return absl::DeadlineExceededError("no converter started within 5 s");
  }
  return m;
}

// Waits (up to 5 s) until the job is in `state` and, when `stage` is given, in that stage.
bool WaitForState(RemoteClient& client, const std::string& job, v1::Job::State state,
                  const std::string& stage = "") {
  for (int i = 0; i < 500; ++i) {
    auto j = client.GetJob(job);
    if (j.ok() && j->state() == state && (stage.empty() || j->stage() == stage)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// Item 1: a job in the reward stage ends CANCELLED promptly, and SIGTERM with a job running
// ends the server promptly (its workers stop in the stage they are in).
TEST(Hardening, CancelAndSigtermArePrompt) {
  Server server(testing_util::FreshDir("hard_cancel"), {"--workers", "1"});
  auto owned = std::make_unique<RemoteClient>(server.address());
  RemoteClient& client = *owned;
  const std::string model = UploadReady(client, "p").name();
  auto job = client.CreatePlanJob(model, Options(0.2));
  ASSERT_TRUE(job.ok()) << job.status();
  ASSERT_TRUE(WaitForState(client, job->name(), v1::Job::RUNNING, "reward"));
  auto t0 = Clock::now();
  ASSERT_TRUE(client.CancelJob(job->name()).ok());
  // Within WaitForState's 5 s, well before the reward stage of spacing 0.2 m would end.
  ASSERT_TRUE(WaitForState(client, job->name(), v1::Job::CANCELLED));
  const double latency_s = SecondsSince(t0);
  std::cout << "cancel latency " << latency_s << " s\n";  // docs/reliability.md
  EXPECT_LT(latency_s, 0.5) << "a cancel during the reward stage ends the job within 0.5 s";

  auto again = client.CreatePlanJob(model, Options(0.2));
  ASSERT_TRUE(again.ok()) << again.status();
  ASSERT_TRUE(WaitForState(client, again->name(), v1::Job::RUNNING, "reward"));
  t0 = Clock::now();
  server.Stop(SIGTERM);
  std::cout << "SIGTERM to exit " << SecondsSince(t0) << " s\n";  // docs/reliability.md
  EXPECT_TRUE(WIFEXITED(server.exit_status()) && WEXITSTATUS(server.exit_status()) == 0);
  EXPECT_EQ(client.GetJob(again->name()).status().code(), absl::StatusCode::kUnavailable)
      << "the server is gone";
}

// A running job tells how far its stage is and, once it has run 2 s, how long it still needs.
TEST(Hardening, RunningJobsSayHowLongTheyHaveLeft) {
  Server server(testing_util::FreshDir("hard_eta"), {"--workers", "1"});
  RemoteClient client(server.address());
  const std::string model = UploadReady(client, "p").name();
  auto job = client.CreatePlanJob(model, Options(0.1));  // ~12,000 candidates: a long reward
  ASSERT_TRUE(job.ok()) << job.status();
  ASSERT_TRUE(WaitForState(client, job->name(), v1::Job::RUNNING, "reward"));
  v1::Job seen;
  for (int i = 0; i < 600 && seen.remaining_s() <= 0; ++i) {
    auto j = client.GetJob(job->name());
    ASSERT_TRUE(j.ok()) << j.status();
    ASSERT_EQ(j->state(), v1::Job::RUNNING) << "the job ended before 2 s of running";
    seen = *j;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_GT(seen.remaining_s(), 0);
  EXPECT_LT(seen.remaining_s(), 3600);
  EXPECT_GT(seen.stage_fraction_done(), 0);
  EXPECT_LT(seen.stage_fraction_done(), 1);
  EXPECT_EQ(seen.stage(), "reward");
  EXPECT_EQ(seen.stage_items_unit(), "candidates");
  EXPECT_GT(seen.stage_items_done(), 0);
  EXPECT_LE(seen.stage_items_done(), seen.stage_items_total());
  EXPECT_NEAR(seen.stage_fraction_done(),
              0.999 * seen.stage_items_done() / seen.stage_items_total(), 1e-9);
  ASSERT_TRUE(client.CancelJob(job->name()).ok());
  ASSERT_TRUE(WaitForState(client, job->name(), v1::Job::CANCELLED));
  auto ended = client.GetJob(job->name());
  ASSERT_TRUE(ended.ok()) << ended.status();
  EXPECT_EQ(ended->remaining_s(), 0) << "nothing left once it ended";
  EXPECT_EQ(ended->stage_items_total(), 0);
}

// The server runs with glibc's huge-page tunable (core/util/huge_pages.h): it started itself
// again, in place, with the tunable in its environment; COVPLAN_HUGE_PAGES=0 keeps it off.
std::string EnvironmentOf(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/environ", std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Hardening, TheServerRunsWithHugePagesUnlessToldNot) {
#ifdef COVPLAN_SANITIZED
  GTEST_SKIP() << "sanitizer builds take no glibc malloc tunables";
#endif
  std::ifstream thp("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string mode;
  if (!std::getline(thp, mode) || mode.find("[madvise]") == std::string::npos) {
    GTEST_SKIP() << "transparent huge pages are not on request (madvise) here: " << mode;
  }
  const char* before = std::getenv("COVPLAN_HUGE_PAGES");
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if ((before != nullptr && std::string(before) == "0") ||
      (tunables != nullptr && std::string(tunables).find("hugetlb") != std::string::npos)) {
    GTEST_SKIP() << "the environment already decides (COVPLAN_HUGE_PAGES or GLIBC_TUNABLES)";
  }
  {
    Server server(testing_util::FreshDir("hard_thp"));
    const std::string env = EnvironmentOf(server.pid());
    EXPECT_NE(env.find("glibc.malloc.hugetlb=1"), std::string::npos);
    RemoteClient client(server.address());
    EXPECT_FALSE(UploadReady(client, "p").name().empty()) << "it serves as usual";
  }
  setenv("COVPLAN_HUGE_PAGES", "0", 1);
  {
    Server server(testing_util::FreshDir("hard_thp_off"));
    EXPECT_EQ(EnvironmentOf(server.pid()).find("glibc.malloc.hugetlb"), std::string::npos);
  }
  unsetenv("COVPLAN_HUGE_PAGES");
}

// Item 4: a failure reason holding bytes that are not UTF-8 (element names of the file) is
// stored as valid UTF-8, so the model can still be read and listed.
TEST(Hardening, FailureReasonsStayReadable) {
  Server server(testing_util::FreshDir("hard_utf8"));
  RemoteClient client(server.address());
  const std::string obj =
      "o bad\xFF\xFEname\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n" + ReadAll(kModel);
  const std::string path = testing_util::WriteInFreshDir("hard_utf8_in", "latin1.obj", obj);
  v1::UploadHeader header;
  header.mutable_target()->add_element_patterns("no element is called this");
  auto m = client.Upload("p", path, header);
  ASSERT_TRUE(m.ok()) << m.status();
  auto done = client.WaitForModel(m->name(), 120);
  ASSERT_TRUE(done.ok()) << done.status();
  EXPECT_EQ(done->state(), v1::Model::FAILED);
  EXPECT_TRUE(IsValidUtf8(done->failure_reason()));
  EXPECT_NE(done->failure_reason().find("bad\\xFF\\xFEname"), std::string::npos)
      << done->failure_reason();
  auto got = client.GetModel(m->name());
  ASSERT_TRUE(got.ok()) << got.status();
  auto list = client.ListModels("p");
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list->size(), 1u);
}

// Item 5: a model deleted while it converts stays deleted.
TEST(Hardening, DeleteDuringConversionIsFinal) {
  COVPLAN_SHARED_MODEL_OR_SKIP(office, "office_a/Office_A_20110811.ifc");
  const std::string data = testing_util::FreshDir("hard_delete");
  Server server(data);
  RemoteClient client(server.address());
  auto m = UploadConverting(client, office, data);
  ASSERT_TRUE(m.ok()) << m.status();
  ASSERT_EQ(Converters(data), 1);
  ASSERT_TRUE(client.DeleteModel(m->name()).ok());
  for (int i = 0; i < 100 && Converters(data) > 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(Converters(data), 0) << "the deleted model's conversion runs on";
  // Long enough for the conversion to end (a model READY again would show here).
  auto other = client.Upload("p", kModel);  // queued behind it on the one converter
  ASSERT_TRUE(other.ok());
  ASSERT_EQ(client.WaitForModel(other->name(), 120)->state(), v1::Model::READY);
  EXPECT_EQ(client.GetModel(m->name()).status().code(), absl::StatusCode::kNotFound);
  auto list = client.ListModels("p");
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list->size(), 1u);
  EXPECT_EQ((*list)[0].name(), other->name());
  EXPECT_EQ(client.CreatePlanJob(m->name(), Options()).status().code(),
            absl::StatusCode::kNotFound);
}

// Item 6: concurrent retries with one request_id create one job; item 12: a request_id of
// 1 MB and a resource name of 10 KB get INVALID_ARGUMENT / NOT_FOUND with a short message.
TEST(Hardening, OneJobPerRequestIdAndBoundedNames) {
  Server server(testing_util::FreshDir("hard_request_id"), {"--max-jobs-per-project", "16"});
  RemoteClient client(server.address());
  const std::string model = UploadReady(client, "p").name();
  std::vector<std::string> names(8);
  std::vector<std::thread> threads;
  for (int i = 0; i < 8; ++i) {
    threads.emplace_back([&, i] {
      RemoteClient own(server.address());
      auto job = own.CreatePlanJob(model, Options(), "retry-42");
      names[i] = job.ok() ? job->name() : job.status().ToString();
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(std::set<std::string>(names.begin(), names.end()).size(), 1u) << names[0];
  auto jobs = client.ListJobs("p");
  ASSERT_TRUE(jobs.ok());
  EXPECT_EQ(jobs->size(), 1u);

  auto huge_id = client.CreatePlanJob(model, Options(), std::string(1 << 20, 'r'));
  EXPECT_EQ(huge_id.status().code(), absl::StatusCode::kInvalidArgument) << huge_id.status();
  EXPECT_NE(huge_id.status().message().find("request_id"), std::string::npos);
  auto long_name = client.GetModel("projects/p/models/" + std::string(10240, 'x'));
  EXPECT_EQ(long_name.status().code(), absl::StatusCode::kInvalidArgument) << long_name.status();
  EXPECT_LE(long_name.status().message().size(), 1100u);
}

// Item 9: values cannot forge log lines, a robot name is bounded, and every failed
// authentication leaves an audit line (without the secret).
TEST(Hardening, LogsAreEscapedAndFailedAuthIsAudited) {
  const std::string dir = testing_util::FreshDir("hard_log");
  const std::string log = dir + "/server.log";
  Server server(dir + "/data", {}, log);
  RemoteClient client(server.address());
  v1::UploadHeader forged;
  forged.mutable_target()->add_element_patterns("x\nFORGED: model READY");
  auto m = client.Upload("p", kModel, forged);
  ASSERT_TRUE(m.ok()) << m.status();
  ASSERT_EQ(client.WaitForModel(m->name(), 120)->state(), v1::Model::FAILED);

  const std::string model = UploadReady(client, "p").name();
  auto job = client.CreatePlanJob(model, Options());
  ASSERT_TRUE(job.ok());
  ASSERT_EQ(client.Watch(job->name(), nullptr, 120)->state(), v1::Job::SUCCEEDED);
  for (const std::string& name :
       {std::string("evil\nFORGED: session"), std::string(4 << 20, 'n')}) {
    robot::RobotSession session(server.address(), job->name(), 0);
    v1::RobotUpdate u;
    u.set_robot(name);
    *u.mutable_position() = v1::Vec3();
    auto r = session.Send(u);
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << r.status();
  }
  {  // item 12: obstacle points must be finite
    robot::RobotSession session(server.address(), job->name(), 0);
    v1::RobotUpdate u;
    u.set_robot("spot-1");
    u.mutable_position()->set_x(1.5);
    u.mutable_position()->set_y(1.5);
    u.add_obstacle_points()->set_x(std::nan(""));
    auto r = session.Send(u);  // answered, the session stays usable (docs/reliability.md)
    ASSERT_TRUE(r.ok()) << r.status();
    bool rejected = false;
    for (const auto& e : *r) {
      rejected |= e.reason() == "update rejected: obstacle_points must be finite";
    }
    EXPECT_TRUE(rejected);
  }
  server.Stop(SIGTERM);
  std::istringstream lines(ReadAll(log));
  size_t longest = 0;
  for (std::string line; std::getline(lines, line);) {
    EXPECT_NE(line.rfind("FORGED", 0), 0u) << line;
    longest = std::max(longest, line.size());
  }
  EXPECT_LT(longest, 8192u);
  EXPECT_NE(ReadAll(log).find("x\\nFORGED"), std::string::npos);  // logged, escaped
}

TEST(Hardening, FailedAuthenticationIsAudited) {
  const std::string dir = testing_util::FreshDir("hard_audit");
  const std::string log = dir + "/server.log";
  Server server(dir + "/data", {"--require-auth"}, log);
  RemoteClient anonymous(server.address());
  EXPECT_EQ(anonymous.ListModels("p").status().code(), absl::StatusCode::kUnauthenticated);
  remote::ConnectionOptions wrong;
  wrong.token = "cvp_0123456789abcdef_" + std::string(64, 'a');
  RemoteClient forged(server.address(), wrong);
  EXPECT_EQ(forged.ListModels("p").status().code(), absl::StatusCode::kUnauthenticated);
  server.Stop(SIGTERM);
  const std::string text = ReadAll(log);
  size_t audits = 0;
  for (size_t at = 0; (at = text.find("authentication failed", at)) != std::string::npos; ++at) {
    ++audits;
  }
  EXPECT_GE(audits, 2u) << text;
  EXPECT_NE(text.find("token id 0123456789abcdef"), std::string::npos);
  EXPECT_EQ(text.find(std::string(64, 'a')), std::string::npos);  // never the secret
}

// Item 2: robot sessions are capped per project and overall; a cap is RESOURCE_EXHAUSTED.
TEST(Hardening, RobotSessionsAreCapped) {
  Server server(testing_util::FreshDir("hard_sessions"),
                {"--max-sessions-per-project", "2", "--max-sessions", "3"});
  RemoteClient client(server.address());
  std::vector<std::string> jobs;
  for (const char* project : {"a", "b"}) {
    const std::string model = UploadReady(client, project).name();
    auto job = client.CreatePlanJob(model, Options());
    ASSERT_TRUE(job.ok());
    ASSERT_EQ(client.Watch(job->name(), nullptr, 120)->state(), v1::Job::SUCCEEDED);
    jobs.push_back(job->name());
  }
  std::vector<std::unique_ptr<robot::RobotSession>> open;
  auto start = [&](const std::string& job) {
    open.push_back(std::make_unique<robot::RobotSession>(server.address(), job, 0));
    v1::RobotUpdate u;
    u.set_robot(absl::StrCat("r", open.size()));
    return open.back()->Send(u).status();
  };
  EXPECT_TRUE(start(jobs[0]).ok());
  EXPECT_TRUE(start(jobs[0]).ok());
  const absl::Status third = start(jobs[0]);
  EXPECT_EQ(third.code(), absl::StatusCode::kResourceExhausted) << third;
  EXPECT_NE(third.message().find("--max-sessions-per-project"), std::string::npos) << third;
  EXPECT_TRUE(start(jobs[1]).ok());          // another project still has room...
  const absl::Status full = start(jobs[1]);  // ...until the server's limit
  EXPECT_EQ(full.code(), absl::StatusCode::kResourceExhausted) << full;
  EXPECT_NE(full.message().find("--max-sessions)"), std::string::npos) << full;
}

// Item 10: a deleted model's plans stay executable, across a restart: their sessions find the
// bundle by the plan's model key.
TEST(Hardening, DeletingAModelKeepsItsPlansExecutable) {
  Server server(testing_util::FreshDir("hard_delete_sessions"));
  RemoteClient client(server.address());
  const std::string model = UploadReady(client, "p").name();
  auto job = client.CreatePlanJob(model, Options());
  ASSERT_TRUE(job.ok());
  ASSERT_EQ(client.Watch(job->name(), nullptr, 120)->state(), v1::Job::SUCCEEDED);
  std::string session_id;
  {
    robot::RobotSession session(server.address(), job->name(), 0);
    v1::RobotUpdate u;
    u.set_robot("spot-1");
    ASSERT_TRUE(session.Send(u).ok());
    session_id = session.session_id();
  }
  ASSERT_TRUE(client.DeleteModel(model).ok());
  server.Stop(SIGTERM);
  server.Start();
  RemoteClient again(server.address());
  robot::RobotSession fresh(server.address(), job->name(), 0);
  v1::RobotUpdate u;
  u.set_robot("spot-2");
  auto events = fresh.Send(u);
  ASSERT_TRUE(events.ok()) << events.status();
  bool next = false;
  for (const auto& e : *events) next |= e.kind() == v1::ExecutionEvent::NEXT_WAYPOINT;
  EXPECT_TRUE(next);
  EXPECT_FALSE(session_id.empty());
}

// Item 11: a server started on a full disk serves what it has; writes fail clearly.
TEST(Hardening, AFullDiskAtStartStillServesReads) {
  const std::string data = testing_util::FreshDir("hard_full_start");
  std::string model, job, address;
  {
    Server server(data);
    address = server.address();
    RemoteClient client(server.address());
    model = UploadReady(client, "p").name();
    auto j = client.CreatePlanJob(model, Options());
    ASSERT_TRUE(j.ok());
    ASSERT_EQ(client.Watch(j->name(), nullptr, 120)->state(), v1::Job::SUCCEEDED);
    job = j->name();
  }
  // No file may grow: a full disk (so no port file either: on the port the first one had).
  Server full(data, {"--listen", address}, "", /*max_file_bytes=*/1);
  RemoteClient client(full.address());
  auto serving = client.Serving();
  ASSERT_TRUE(serving.ok() && *serving);
  EXPECT_EQ(client.GetModel(model)->state(), v1::Model::READY);
  auto plan = client.GetPlan(job);
  ASSERT_TRUE(plan.ok()) << plan.status();
  EXPECT_GT(plan->viewpoints_size(), 0);
  auto upload = client.Upload("p", kModel);
  EXPECT_EQ(upload.status().code(), absl::StatusCode::kUnavailable) << upload.status();
}

// Item 11: per-project quotas on stored bytes and models; another project is not affected.
TEST(Hardening, ProjectQuotasOnBytesAndModels) {
  const uint64_t size = std::filesystem::file_size(kModel);
  {
    Server server(testing_util::FreshDir("hard_quota_bytes"),
                  {"--max-project-bytes", std::to_string(size * 3 / 2)});
    RemoteClient client(server.address());
    ASSERT_TRUE(client.Upload("a", kModel).ok());
    auto second = client.Upload("a", kModel);
    EXPECT_EQ(second.status().code(), absl::StatusCode::kResourceExhausted) << second.status();
    EXPECT_NE(second.status().message().find("--max-project-bytes"), std::string::npos);
    EXPECT_TRUE(client.Upload("b", kModel).ok()) << "another project has its own quota";
  }
  {
    // Two uploads arriving at once: the second is refused while the first is still coming in
    // (its header counts), and the first completes.
    Server server(testing_util::FreshDir("hard_quota_race"),
                  {"--max-project-bytes", std::to_string(size * 3 / 2)});
    auto channel = grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials());
    auto stub = v1::ModelService::NewStub(channel);
    grpc::ClientContext ctx;
    v1::Model model;
    auto writer = stub->UploadModel(&ctx, &model);
    v1::UploadModelRequest header;
    header.mutable_header()->set_project_id("a");
    header.mutable_header()->set_file_name("artificial_building.obj");
    header.mutable_header()->set_size_bytes(size);
    ASSERT_TRUE(writer->Write(header));
    // The header is on its way; the server reads it as soon as it arrives (nothing else is
    // observable of a stream that has not ended).
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    RemoteClient client(server.address());
    auto second = client.Upload("a", kModel);
    EXPECT_EQ(second.status().code(), absl::StatusCode::kResourceExhausted) << second.status();
    EXPECT_NE(second.status().message().find("receives"), std::string::npos)
        << second.status().message();
    const std::string bytes = ReadAll(kModel);
    v1::UploadModelRequest chunk;
    chunk.set_chunk(bytes);
    ASSERT_TRUE(writer->Write(chunk));
    writer->WritesDone();
    const grpc::Status done = writer->Finish();
    EXPECT_TRUE(done.ok()) << done.error_message();
  }
  Server server(testing_util::FreshDir("hard_quota_models"), {"--max-models-per-project", "1"});
  RemoteClient client(server.address());
  auto first = client.Upload("a", kModel);
  ASSERT_TRUE(first.ok());
  auto second = client.Upload("a", kModel);
  EXPECT_EQ(second.status().code(), absl::StatusCode::kResourceExhausted) << second.status();
  EXPECT_NE(second.status().message().find("--max-models-per-project"), std::string::npos);
  ASSERT_TRUE(client.DeleteModel(first->name()).ok());
  EXPECT_TRUE(client.Upload("a", kModel).ok()) << "room again after a delete";
}

// Item 12: idle upload streams cannot make a thread each without bound.
TEST(Hardening, IdleUploadStreamsAreBoundedByTheThreadQuota) {
  Server server(testing_util::FreshDir("hard_threads"), {"--max-rpc-threads", "32"});
  const auto threads = [&] {
    std::istringstream status(ReadAll("/proc/" + std::to_string(server.pid()) + "/status"));
    for (std::string line; std::getline(status, line);) {
      if (line.rfind("Threads:", 0) == 0) return std::atoi(line.c_str() + 8);
    }
    return -1;
  };
  auto channel = grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials());
  auto stub = v1::ModelService::NewStub(channel);
  struct Open {
    grpc::ClientContext ctx;
    v1::Model model;
    std::unique_ptr<grpc::ClientWriter<v1::UploadModelRequest>> writer;
  };
  std::vector<std::unique_ptr<Open>> open;
  for (int i = 0; i < 200; ++i) {
    open.push_back(std::make_unique<Open>());
    open.back()->ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
    open.back()->writer = stub->UploadModel(&open.back()->ctx, &open.back()->model);
    v1::UploadModelRequest header;
    header.mutable_header()->set_project_id("p");
    header.mutable_header()->set_file_name("idle.obj");
    header.mutable_header()->set_size_bytes(1000);
    open.back()->writer->Write(header);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const int held = threads();
  std::cout << "server threads with 200 idle uploads: " << held << "\n";
  EXPECT_LT(held, 100);
  for (auto& o : open) o->ctx.TryCancel();
  open.clear();
  RemoteClient client(server.address());
  auto serving = client.Serving();
  EXPECT_TRUE(serving.ok() && *serving);
  EXPECT_TRUE(UploadReady(client, "p").state() == v1::Model::READY);
}

// Item 3: projects take turns on the converters: with one converter busy on project A's first
// building and A's second queued before B's upload, B's model is converted next.
TEST(Hardening, ProjectsTakeTurnsOnTheConverters) {
  COVPLAN_SHARED_MODEL_OR_SKIP(office, "office_a/Office_A_20110811.ifc");
  Server server(testing_util::FreshDir("hard_fair"), {"--converters", "1"});
  RemoteClient client(server.address());
  auto a1 = client.Upload("a", office);
  ASSERT_TRUE(a1.ok()) << a1.status();
  v1::UploadHeader other;  // another bundle key: a second conversion of the office
  other.set_doors(v1::DOORS_CLOSED);
  auto a2 = client.Upload("a", office, other);
  ASSERT_TRUE(a2.ok()) << a2.status();
  auto b = client.Upload("b", kModel);
  ASSERT_TRUE(b.ok()) << b.status();
  auto ready = client.WaitForModel(b->name(), 120);
  ASSERT_TRUE(ready.ok());
  EXPECT_EQ(ready->state(), v1::Model::READY);
  EXPECT_EQ(client.GetModel(a1->name())->state(), v1::Model::READY);
  EXPECT_EQ(client.GetModel(a2->name())->state(), v1::Model::CONVERTING)
      << "project b's upload went before project a's second one";
}

// Item 7: a kill -9 leaves no converter running and the restart removes the partial upload;
// item 12: the data files are private to the server's user.
TEST(Hardening, KillLeavesNoConverterAndNoPartialUpload) {
  COVPLAN_SHARED_MODEL_OR_SKIP(office, "office_a/Office_A_20110811.ifc");
  const std::string data = testing_util::FreshDir("hard_kill");
  Server server(data);
  RemoteClient client(server.address());
  auto m = UploadConverting(client, office, data);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(Converters(data), 1);
  { std::ofstream(data + "/uploads/receiving-0x1-1") << std::string(1 << 20, 'x'); }
  server.Stop(SIGKILL);
  for (int i = 0; i < 100 && Converters(data) > 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(Converters(data), 0) << "the converter outlived its server";
  server.Start();
  EXPECT_FALSE(std::filesystem::exists(data + "/uploads/receiving-0x1-1"));
  // The interrupted conversion runs again, alone.
  for (int i = 0; i < 500 && Converters(data) == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(Converters(data), 1);
  struct stat st {};
  ASSERT_EQ(stat((data + "/covplan.sqlite").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 077, 0u) << std::oct << st.st_mode;
  auto files = std::filesystem::recursive_directory_iterator(data + "/uploads");
  for (const auto& f : files) {
    ASSERT_EQ(stat(f.path().c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 077, 0u) << f.path() << " " << std::oct << st.st_mode;
  }
}

}  // namespace
}  // namespace covplan
