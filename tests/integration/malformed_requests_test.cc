// Malformed and oversized requests against the real server, as a table: each row is one
// request, the status code it must get and a word its message must contain (the table in
// docs/reliability.md). After all of them the server still serves and plans.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>

#include "client/remote/remote_client.h"
#include "core/util/sha256.h"
#include "covplan/v1/service.grpc.pb.h"
#include "tests/support/server_process.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

using remote::RemoteClient;

const std::string kModel = testing_util::DataPath("artificial_building.obj");

v1::PlanOptions Good() {
  v1::PlanOptions o;
  o.mutable_start()->set_x(1.5);
  o.mutable_start()->set_y(1.5);
  o.set_selector("greedy");  // the service, not the selection, is under test
  return o;
}

// An upload written by hand: the header, then `send` of the file's bytes (all of them when
// send < 0), so a test can stop half-way or send more than announced.
absl::Status RawUpload(const std::string& address, v1::UploadHeader header,
                       const std::string& bytes, long send = -1, v1::Model* out = nullptr) {
  auto stub =
      v1::ModelService::NewStub(grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
  grpc::ClientContext ctx;
  v1::Model model;
  auto writer = stub->UploadModel(&ctx, &model);
  v1::UploadModelRequest msg;
  *msg.mutable_header() = header;
  writer->Write(msg);
  const size_t n = send < 0 ? bytes.size() : static_cast<size_t>(send);
  for (size_t at = 0; at < n; at += 1 << 16) {
    v1::UploadModelRequest chunk;
    chunk.set_chunk(bytes.substr(at, std::min<size_t>(1 << 16, n - at)));
    if (!writer->Write(chunk)) break;
  }
  writer->WritesDone();
  const grpc::Status s = writer->Finish();
  if (out != nullptr) *out = model;
  return absl::Status(static_cast<absl::StatusCode>(s.error_code()), s.error_message());
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

v1::UploadHeader Header(const std::string& project, const std::string& bytes) {
  v1::UploadHeader h;
  h.set_project_id(project);
  h.set_file_name("building.obj");
  h.set_size_bytes(bytes.size());
  return h;
}

// A flat grid of 2 x n x n triangles (an OBJ floor), for the triangle limit.
std::string Grid(int n) {
  std::string obj;
  for (int y = 0; y <= n; ++y) {
    for (int x = 0; x <= n; ++x) obj += "v " + std::to_string(x) + " " + std::to_string(y) + " 0\n";
  }
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const int a = y * (n + 1) + x + 1, b = a + 1, c = a + n + 1, d = c + 1;
      obj += "f " + std::to_string(a) + " " + std::to_string(b) + " " + std::to_string(d) + "\n";
      obj += "f " + std::to_string(a) + " " + std::to_string(d) + " " + std::to_string(c) + "\n";
    }
  }
  return obj;
}

struct Row {
  std::string what;
  std::function<absl::Status()> request;
  absl::StatusCode code;
  std::string message_contains;
};

TEST(MalformedRequests, EachGetsItsStatusAndTheServerKeepsServing) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  Server server(testing_util::FreshDir("malformed"),
                {"--max-upload-bytes", "2000000", "--max-triangles", "5000", "--workers", "1",
                 "--max-jobs-per-project", "1", "--max-candidate-target-pairs", "1e9",
                 "--conversion-memory-bytes", "3000000000"});
  RemoteClient client(server.address());
  auto ready = client.Upload("p", kModel);
  ASSERT_TRUE(ready.ok()) << ready.status();
  ASSERT_EQ(client.WaitForModel(ready->name(), 120)->state(), v1::Model::READY);
  const std::string model = ready->name();
  const std::string obj = ReadFile(kModel);

  auto plan_with = [&](const std::function<void(v1::PlanOptions&)>& change) {
    return [&, change]() {
      v1::PlanOptions o = Good();
      change(o);
      return client.CreatePlanJob(model, o).status();
    };
  };
  // A model that converts but whose conversion must fail: returns the model's failure reason
  // as a FAILED_PRECONDITION from CreatePlanJob (what a client sees when it plans on it).
  auto failed_model = [&](v1::UploadHeader h, const std::string& bytes) {
    return [&, h, bytes]() -> absl::Status {
      v1::Model m;
      if (auto s = RawUpload(server.address(), h, bytes, -1, &m); !s.ok()) return s;
      auto done = client.WaitForModel(m.name(), 120);
      if (!done.ok()) return done.status();
      EXPECT_EQ(done->state(), v1::Model::FAILED) << h.ShortDebugString();
      return client.CreatePlanJob(m.name(), Good()).status();
    };
  };
  v1::UploadHeader empty_selection = Header("p", obj);
  empty_selection.mutable_target()->add_element_patterns("^no element is called this$");
  v1::UploadHeader empty_box = Header("p", obj);
  auto* box = empty_box.mutable_target()->add_boxes();  // 100 m above the building
  box->mutable_min()->set_z(100);
  box->mutable_max()->set_x(1);
  box->mutable_max()->set_y(1);
  box->mutable_max()->set_z(101);
  v1::UploadHeader bad_regex = Header("p", obj);
  bad_regex.mutable_target()->add_element_patterns("([unclosed");
  // ^(a+)+$ against a name of 40 a's and a '!': exponential for a backtracking engine.
  const std::string redos_obj =
      obj + "\no " + std::string(40, 'a') + "!\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n";
  v1::UploadHeader redos = Header("p", redos_obj);
  redos.mutable_target()->add_element_patterns("^(a+)+$");
  std::string noise(3000, '\0');  // random bytes named .gltf (seeded)
  std::mt19937 random_bytes(1);
  for (char& c : noise) c = static_cast<char>(random_bytes());
  v1::UploadHeader noise_header = Header("p", noise);
  noise_header.set_file_name("noise.gltf");
  v1::UploadHeader tiny = Header("p", obj);  // the 16 m sample at 16 mm
  tiny.mutable_transform()->set_scale(0.001);
  v1::UploadHeader robot_path = Header("p", obj);
  robot_path.set_robot("../../etc/passwd");
  v1::UploadHeader wrong_sha = Header("p", obj);
  wrong_sha.set_sha256(std::string(64, '0'));
  v1::UploadHeader traversal = Header("p", obj);
  traversal.set_file_name("../../covplan.sqlite");
  const std::string grid = Grid(60);  // 7,200 triangles
  // An IFC header with an empty FILE_SCHEMA (assimp reads out of bounds on it): web-ifc refuses
  // it. (The other model files of tests/data/fuzz/mesh/: the test below.)
  const std::string schemaless_ifc = ReadFile(
      COVPLAN_SOURCE_TEST_DATA_DIR "/fuzz/mesh/assimp-ifc-empty-file-schema-wild-read.ifc");
  v1::UploadHeader schemaless_header = Header("p", schemaless_ifc);
  schemaless_header.set_file_name("schemaless.ifc");
  v1::SensorProfile inverted_range;
  inverted_range.set_name("inverted");
  inverted_range.set_horizontal_fov_deg(360);
  inverted_range.set_vertical_min_deg(-15);
  inverted_range.set_vertical_max_deg(15);
  inverted_range.set_min_range_m(10);
  inverted_range.set_max_range_m(1);
  v1::SensorProfile no_fov = inverted_range;
  no_fov.set_name("blind");
  no_fov.set_horizontal_fov_deg(0);
  no_fov.set_min_range_m(0.5);
  no_fov.set_max_range_m(10);

  using C = absl::StatusCode;
  const std::vector<Row> rows = {
      {"start NaN", plan_with([&](auto& o) { o.mutable_start()->set_x(nan); }), C::kInvalidArgument,
       "start"},
      {"start +Inf", plan_with([&](auto& o) { o.mutable_start()->set_y(inf); }),
       C::kInvalidArgument, "start"},
      {"start outside the model", plan_with([](auto& o) { o.mutable_start()->set_x(500); }),
       C::kInvalidArgument, "start"},
      {"start 50 m above any floor", plan_with([](auto& o) { o.mutable_start()->set_z(50); }),
       C::kInvalidArgument, "start"},
      {"negative overlap factor", plan_with([](auto& o) { o.set_overlap_factor(-1); }),
       C::kInvalidArgument, "overlap_factor"},
      {"NaN overlap factor", plan_with([&](auto& o) { o.set_overlap_factor(nan); }),
       C::kInvalidArgument, "overlap_factor"},
      {"negative candidate spacing", plan_with([](auto& o) { o.set_candidate_spacing_m(-0.5); }),
       C::kInvalidArgument, "candidate_spacing_m"},
      {"Inf candidate spacing", plan_with([&](auto& o) { o.set_candidate_spacing_m(inf); }),
       C::kInvalidArgument, "candidate_spacing_m"},
      {"sensor range min > max",
       plan_with([&](auto& o) { *o.mutable_custom_sensor() = inverted_range; }),
       C::kInvalidArgument, "range"},
      {"sensor FOV 0", plan_with([&](auto& o) { *o.mutable_custom_sensor() = no_fov; }),
       C::kInvalidArgument, "FOV"},
      {"sensor given as a server path", plan_with([](auto& o) { o.set_sensor("/etc/passwd"); }),
       C::kInvalidArgument, "profile name"},
      {"unknown sensor", plan_with([](auto& o) { o.set_sensor("lidar9000"); }), C::kInvalidArgument,
       "sensor"},
      {"unknown selector", plan_with([](auto& o) { o.set_selector("best"); }), C::kInvalidArgument,
       "selector"},
      {"range_fov listed 100,000 times", plan_with([](auto& o) {
         for (int i = 0; i < 100000; ++i) o.add_checks("range_fov");
       }),
       C::kInvalidArgument, "each at most once"},
      {"a check listed twice", plan_with([](auto& o) {
         o.add_checks("range_fov");
         o.add_checks("range_fov");
       }),
       C::kInvalidArgument, "listed twice"},
      {"min_reward above the model's target count",
       plan_with([](auto& o) { o.set_min_reward(4294967295u); }), C::kInvalidArgument,
       "no viewpoint could be chosen"},
      {"greedy_no_redundancy with min_reward 0", plan_with([](auto& o) {
         o.set_selector("greedy_no_redundancy");
         o.set_min_reward(0);
       }),
       C::kInvalidArgument, "max_lost"},
      {"unknown visibility check", plan_with([](auto& o) { o.add_checks("xray"); }),
       C::kInvalidArgument, "checks"},
      {"unknown TSP solver", plan_with([](auto& o) { o.set_tsp("quantum"); }), C::kInvalidArgument,
       "tsp"},
      {"a million candidates (spacing 1 cm)",
       plan_with([](auto& o) { o.set_candidate_spacing_m(0.01); }), C::kResourceExhausted,
       "candidate-target pairs"},
      {"empty target selection", failed_model(empty_selection, obj), C::kFailedPrecondition,
       "target"},
      {"zero-area target (a box around nothing)", failed_model(empty_box, obj),
       C::kFailedPrecondition, "target"},
      {"bad target regex", failed_model(bad_regex, obj), C::kFailedPrecondition, "pattern"},
      {"random bytes as .gltf (the reason was '^', the parser's caret line)",
       failed_model(noise_header, noise), C::kFailedPrecondition, "No suitable reader found"},
      {"the building scaled to 16 mm", failed_model(tiny, obj), C::kFailedPrecondition,
       "far too small for a building: check --scale"},
      {"target pattern ^(a+)+$ on a 41-character name (RE2: linear time)",
       failed_model(redos, redos_obj), C::kFailedPrecondition, "matches no triangle"},
      {"more triangles than --max-triangles", failed_model(Header("p", grid), grid),
       C::kFailedPrecondition, "--max-triangles"},
      {"an IFC header with an empty FILE_SCHEMA (fuzz finding)",
       failed_model(schemaless_header, schemaless_ifc), C::kFailedPrecondition,
       "web-ifc could not open it"},
      {"upload larger than --max-upload-bytes",
       [&] {
         v1::UploadHeader h = Header("p", obj);
         h.set_size_bytes(3000000);
         return RawUpload(server.address(), h, obj);
       },
       C::kResourceExhausted, "limit"},
      {"upload that stops half-way",
       [&] { return RawUpload(server.address(), Header("p", obj), obj, obj.size() / 2); },
       C::kInvalidArgument, "stopped after"},
      {"upload longer than announced",
       [&] {
         v1::UploadHeader h = Header("p", obj);
         h.set_size_bytes(obj.size() / 2);
         return RawUpload(server.address(), h, obj);
       },
       C::kInvalidArgument, "more than"},
      {"upload whose sha256 does not match",
       [&] { return RawUpload(server.address(), wrong_sha, obj); }, C::kDataLoss, "sha256"},
      {"upload without a header",
       [&] {
         v1::UploadHeader none;
         return RawUpload(server.address(), none, obj);
       },
       C::kInvalidArgument, "project_id"},
      {"file name with a path", [&] { return RawUpload(server.address(), traversal, obj); },
       C::kInvalidArgument, "file_name"},
      {"robot given as a server path", [&] { return RawUpload(server.address(), robot_path, obj); },
       C::kInvalidArgument, "profile name"},
      {"unknown robot (the answer names no server path)",
       [&] {
         v1::UploadHeader h = Header("p", obj);
         h.set_robot("walker9000");
         auto s = RawUpload(server.address(), h, obj);
         if (s.message().find('/') != std::string::npos) return absl::InternalError(s.ToString());
         return s;
       },
       C::kInvalidArgument, "no robot profile 'walker9000' on this server"},
      {"project id with a path", [&] { return client.ListModels("../p").status(); },
       C::kInvalidArgument, "project_id"},
      {"unknown model",
       [&] { return client.CreatePlanJob("projects/p/models/none", Good()).status(); },
       C::kNotFound, "none"},
      {"model name in no project",
       [&] { return client.CreatePlanJob("models/x", Good()).status(); }, C::kInvalidArgument,
       "projects/"},
      {"unknown job", [&] { return client.GetJob("projects/p/jobs/none").status(); }, C::kNotFound,
       "none"},
      {"unknown project's jobs are empty, not an error",
       [&] {
         auto jobs = client.ListJobs("nobody");
         if (!jobs.ok()) return jobs.status();
         return jobs->empty() ? absl::OkStatus() : absl::InternalError("jobs of nobody");
       },
       C::kOk, ""},
      {"a plan of a job that is not done (wrong state)",
       [&] {
         auto job = client.CreatePlanJob(model, Good());
         if (!job.ok()) return job.status();
         auto plan = client.GetPlan(job->name()).status();
         client.Watch(job->name(), nullptr, 120).IgnoreError();
         return plan;
       },
       C::kFailedPrecondition, "plan"},
      {"a second job over the project quota",
       [&] {
         auto first = client.CreatePlanJob(model, Good());
         if (!first.ok()) return first.status();
         auto second = client.CreatePlanJob(model, Good()).status();
         client.Watch(first->name(), nullptr, 120).IgnoreError();
         return second;
       },
       C::kResourceExhausted, "quota"},
      // A finished job leaves the quota as soon as a watcher sees it finish (its last state is
      // written to the job store after the watchers are told).
      {"jobs one after another at a quota of one",
       [&] {
         for (int i = 0; i < 5; ++i) {
           auto job = client.CreatePlanJob(model, Good());
           if (!job.ok()) return job.status();
           if (auto s = client.Watch(job->name(), nullptr, 120); !s.ok()) return s.status();
         }
         return absl::OkStatus();
       },
       C::kOk, ""},
  };
  for (const Row& row : rows) {
    const absl::Status s = row.request();
    EXPECT_EQ(s.code(), row.code) << row.what << ": " << s;
    EXPECT_NE(s.message().find(row.message_contains), std::string::npos)
        << row.what << ": the message should say '" << row.message_contains << "': " << s;
    auto serving = client.Serving();
    ASSERT_TRUE(serving.ok() && *serving) << "the server stopped serving after: " << row.what;
    std::printf("%-45s -> %-20s %s\n", row.what.c_str(), absl::StatusCodeToString(s.code()).c_str(),
                std::string(s.message()).c_str());
  }
  // And it still plans.
  auto job = client.CreatePlanJob(model, Good());
  ASSERT_TRUE(job.ok()) << job.status();
  EXPECT_EQ(client.Watch(job->name(), nullptr, 120)->state(), v1::Job::SUCCEEDED);
}

// Every model file of tests/data/fuzz/mesh/ (fuzz inputs on which the import crashes, hangs or
// allocates without end): the converter's sandbox, not checks of the formats, keeps the server up.
// Each model ends FAILED with a reason that names no server path; the server serves throughout and
// still converts a good model after them.
TEST(MalformedRequests, EveryModelFileTheFuzzersFoundFailsAndTheServerGoesOn) {
  const std::string data = testing_util::FreshDir("fuzz_models");
  Server server(data, {"--conversion-timeout", "10", "--conversion-seconds-per-mb", "0",
                       "--conversion-memory-bytes", "2000000000", "--converters", "2"});
  RemoteClient client(server.address());
  std::vector<std::pair<std::string, std::string>> models;  // file, model name
  for (const auto& entry : std::filesystem::directory_iterator(
           std::string(COVPLAN_SOURCE_TEST_DATA_DIR) + "/fuzz/mesh")) {
    auto m = client.Upload("fuzz", entry.path().string());
    ASSERT_TRUE(m.ok()) << entry.path() << ": " << m.status();
    models.emplace_back(entry.path().filename().string(), m->name());
  }
  ASSERT_GE(models.size(), 20u);
  for (const auto& [file, name] : models) {
    auto done = client.WaitForModel(name, 120);
    ASSERT_TRUE(done.ok()) << file << ": " << done.status();
    EXPECT_EQ(done->state(), v1::Model::FAILED) << file;
    EXPECT_FALSE(done->failure_reason().empty()) << file;
    EXPECT_EQ(done->failure_reason().find(data), std::string::npos) << done->failure_reason();
    std::printf("%-62s %s\n", file.c_str(), done->failure_reason().substr(0, 150).c_str());
    auto serving = client.Serving();
    ASSERT_TRUE(serving.ok() && *serving) << "the server stopped serving after " << file;
  }
  auto good = client.Upload("fuzz", kModel);
  ASSERT_TRUE(good.ok()) << good.status();
  EXPECT_EQ(client.WaitForModel(good->name(), 120)->state(), v1::Model::READY);
}

}  // namespace
}  // namespace covplan
