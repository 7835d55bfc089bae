// The API's contract for a platform team, against the real server (issue 23): every error carries
// google.rpc details (an ErrorInfo of domain covplan.dev with a stable reason, a BadRequest
// naming the field at fault); malformed names and unsupported files are INVALID_ARGUMENT before
// anything is stored; page tokens are opaque, bound to their list and validated; a request_id
// names one request; a job ended by a shutdown says so.
#include <google/protobuf/util/time_util.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <thread>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "client/remote/error_details.h"
#include "client/remote/remote_client.h"
#include "core/util/sha256.h"
#include "covplan/v1/service.grpc.pb.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "tests/support/server_process.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

namespace fs = std::filesystem;
using remote::ErrorDomain;
using remote::ErrorFields;
using remote::ErrorMetadata;
using remote::ErrorReason;
using remote::FromGrpc;
using remote::RemoteClient;

const std::string kModel = testing_util::DataPath("artificial_building.obj");

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

v1::PlanOptions Greedy() {
  v1::PlanOptions o;
  o.mutable_start()->set_x(1.5);
  o.mutable_start()->set_y(1.5);
  o.set_selector("greedy");
  return o;
}

// Raw stubs, so a test sets the fields the client library fills itself.
struct Stubs {
  Stubs(const std::string& address, const std::string& token = "") : token(token) {
    auto channel = grpc::CreateChannel(address, grpc::InsecureChannelCredentials());
    models = v1::ModelService::NewStub(channel);
    planning = v1::PlanningService::NewStub(channel);
  }
  std::unique_ptr<grpc::ClientContext> Context() const {
    auto ctx = std::make_unique<grpc::ClientContext>();
    ctx->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
    if (!token.empty()) ctx->AddMetadata("authorization", "Bearer " + token);
    return ctx;
  }
  absl::Status Upload(v1::UploadHeader header, const std::string& bytes,
                      v1::Model* out = nullptr) const {
    auto ctx = Context();
    v1::Model model;
    auto writer = models->UploadModel(ctx.get(), &model);
    v1::UploadModelRequest msg;
    *msg.mutable_header() = header;
    writer->Write(msg);
    v1::UploadModelRequest chunk;
    chunk.set_chunk(bytes);
    writer->Write(chunk);
    writer->WritesDone();
    const absl::Status s = FromGrpc(writer->Finish());
    if (out != nullptr) *out = model;
    return s;
  }
  absl::StatusOr<v1::ListModelsResponse> ListModels(const std::string& project, int page_size,
                                                    const std::string& token_in) const {
    v1::ListModelsRequest req;
    req.set_project_id(project);
    req.set_page_size(page_size);
    req.set_page_token(token_in);
    v1::ListModelsResponse out;
    auto ctx = Context();
    if (auto s = FromGrpc(models->ListModels(ctx.get(), req, &out)); !s.ok()) return s;
    return out;
  }
  absl::StatusOr<v1::ListJobsResponse> ListJobs(const std::string& project, v1::Job::State state,
                                                int page_size, const std::string& token_in) const {
    v1::ListJobsRequest req;
    req.set_project_id(project);
    req.set_state(state);
    req.set_page_size(page_size);
    req.set_page_token(token_in);
    v1::ListJobsResponse out;
    auto ctx = Context();
    if (auto s = FromGrpc(planning->ListJobs(ctx.get(), req, &out)); !s.ok()) return s;
    return out;
  }
  std::string token;
  std::unique_ptr<v1::ModelService::Stub> models;
  std::unique_ptr<v1::PlanningService::Stub> planning;
};

v1::UploadHeader Header(const std::string& project, const std::string& file_name,
                        const std::string& bytes) {
  v1::UploadHeader h;
  h.set_project_id(project);
  h.set_file_name(file_name);
  h.set_size_bytes(bytes.size());
  return h;
}

size_t FilesUnder(const std::string& dir) {
  size_t n = 0;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); it != fs::end(it); ++it) {
    n += it->is_regular_file();
  }
  return n;
}

struct Row {
  std::string what;
  std::function<absl::Status()> request;
  absl::StatusCode code;
  std::string reason;
  std::string field;  // the BadRequest's first field; empty: no BadRequest expected
};

TEST(ApiContract, EveryErrorCarriesAReasonAndTheFieldAtFault) {
  const std::string data = testing_util::FreshDir("api_errors");
  Server server(data, {"--require-auth", "--workers", "1"});
  const std::string token = TokenAdmin(data, "create --project p");
  const std::string other_token = TokenAdmin(data, "create --project q");
  ASSERT_EQ(token.rfind("cvp_", 0), 0u) << token;
  RemoteClient client(server.address(), 60, token);
  const Stubs stubs(server.address(), token);
  auto ready = client.Upload("p", kModel);
  ASSERT_TRUE(ready.ok()) << ready.status();
  ASSERT_EQ(client.WaitForModel(ready->name(), 120)->state(), v1::Model::READY);
  const std::string model = ready->name();
  const std::string obj = ReadFile(kModel);
  auto first = client.CreatePlanJob(model, Greedy(), "plan-7");
  ASSERT_TRUE(first.ok()) << first.status();
  const size_t uploads_before = FilesUnder(data + "/uploads");

  v1::UploadHeader with_sha = Header("p", "building.obj", obj);
  with_sha.set_sha256("xyz");
  v1::UploadHeader zeros_sha = Header("p", "building.obj", obj);
  zeros_sha.set_sha256(std::string(64, '0'));
  v1::PlanOptions other = Greedy();
  other.set_overlap_factor(1.5);
  v1::PlanOptions bad = Greedy();
  bad.set_overlap_factor(-1);
  v1::SweepAxes axes;
  axes.add_overlap_factor(1.0);

  using C = absl::StatusCode;
  const std::vector<Row> rows = {
      {"empty model name", [&] { return client.GetModel("").status(); }, C::kInvalidArgument,
       "MALFORMED_NAME", "name"},
      {"model name without an id", [&] { return client.GetModel("projects/p/models/").status(); },
       C::kInvalidArgument, "MALFORMED_NAME", "name"},
      {"a job's name where a model's belongs",
       [&] { return client.GetModel("projects/p/jobs/j1").status(); }, C::kInvalidArgument,
       "MALFORMED_NAME", "name"},
      {"job name with a path", [&] { return client.GetJob("projects/p/jobs/../x").status(); },
       C::kInvalidArgument, "MALFORMED_NAME", "name"},
      {"model name in no project",
       [&] { return client.CreatePlanJob("models/x", Greedy()).status(); }, C::kInvalidArgument,
       "MALFORMED_NAME", "model"},
      {"plan of a malformed job name", [&] { return client.GetPlan("garbage").status(); },
       C::kInvalidArgument, "MALFORMED_NAME", "job"},
      {"a long name cut inside a UTF-8 character (its details still parse)",
       [&] {
         return client.GetModel("projects/p/models/" + std::string(181, 'x') + "\xc3\xa9x")
             .status();
       },
       C::kInvalidArgument, "MALFORMED_NAME", "name"},
      {"unknown model", [&] { return client.GetModel("projects/p/models/none").status(); },
       C::kNotFound, "MODEL_NOT_FOUND", ""},
      {"unknown job", [&] { return client.GetJob("projects/p/jobs/none").status(); }, C::kNotFound,
       "JOB_NOT_FOUND", ""},
      {"a .txt upload", [&] { return stubs.Upload(Header("p", "notes.txt", obj), obj); },
       C::kInvalidArgument, "UNSUPPORTED_FILE_TYPE", "header.file_name"},
      {"an upload without an extension",
       [&] { return stubs.Upload(Header("p", "building", obj), obj); }, C::kInvalidArgument,
       "UNSUPPORTED_FILE_TYPE", "header.file_name"},
      {"sha256 that is no digest", [&] { return stubs.Upload(with_sha, obj); }, C::kInvalidArgument,
       "INVALID_CHECKSUM", "header.sha256"},
      {"sha256 of other bytes", [&] { return stubs.Upload(zeros_sha, obj); }, C::kDataLoss,
       "CHECKSUM_MISMATCH", "header.sha256"},
      {"upload without a header", [&] { return stubs.Upload(v1::UploadHeader(), obj); },
       C::kInvalidArgument, "INVALID_PROJECT_ID", "header.project_id"},
      {"page_size -1", [&] { return stubs.ListModels("p", -1, "").status(); }, C::kInvalidArgument,
       "INVALID_PAGE_SIZE", "page_size"},
      {"a garbage page token", [&] { return stubs.ListModels("p", 10, "garbage").status(); },
       C::kInvalidArgument, "INVALID_PAGE_TOKEN", "page_token"},
      {"an offset as page token", [&] { return stubs.ListModels("p", 10, "2").status(); },
       C::kInvalidArgument, "INVALID_PAGE_TOKEN", "page_token"},
      {"a state that is none",
       [&] { return stubs.ListJobs("p", static_cast<v1::Job::State>(99), 0, "").status(); },
       C::kInvalidArgument, "INVALID_FILTER", "state"},
      {"invalid plan options", [&] { return client.CreatePlanJob(model, bad).status(); },
       C::kInvalidArgument, "INVALID_PLAN_OPTIONS", "options"},
      {"a request_id reused with other options",
       [&] { return client.CreatePlanJob(model, other, "plan-7").status(); }, C::kAlreadyExists,
       "REQUEST_ID_REUSED", "request_id"},
      {"a plan job's request_id reused for a sweep",
       [&] { return client.CreateSweep(model, Greedy(), axes, "plan-7").status(); },
       C::kAlreadyExists, "REQUEST_ID_REUSED", "request_id"},
      {"a request_id of 1 MiB",
       [&] { return client.CreatePlanJob(model, Greedy(), std::string(1 << 20, 'r')).status(); },
       C::kInvalidArgument, "REQUEST_ID_TOO_LONG", "request_id"},
      {"another project's token",
       [&] {
         RemoteClient q(server.address(), 60, other_token);
         return q.GetModel(model).status();
       },
       C::kPermissionDenied, "TOKEN_WRONG_PROJECT", ""},
      {"no token",
       [&] {
         Stubs none(server.address());
         return none.ListModels("p", 0, "").status();
       },
       C::kUnauthenticated, "TOKEN_MISSING", ""},
      {"a token that is none",
       [&] {
         Stubs garbage(server.address(), "hello");
         return garbage.ListModels("p", 0, "").status();
       },
       C::kUnauthenticated, "TOKEN_MALFORMED", ""},
  };
  for (const Row& row : rows) {
    const absl::Status s = row.request();
    EXPECT_EQ(s.code(), row.code) << row.what << ": " << s;
    EXPECT_EQ(ErrorDomain(s), "covplan.dev") << row.what << ": " << s;
    EXPECT_EQ(ErrorReason(s), row.reason) << row.what << ": " << s;
    const auto fields = ErrorFields(s);
    if (row.field.empty()) {
      EXPECT_TRUE(fields.empty()) << row.what;
    } else {
      EXPECT_EQ(fields, std::vector<std::string>{row.field}) << row.what << ": " << s;
    }
    EXPECT_EQ(s.message().find(data), std::string::npos) << row.what << ": " << s;
    std::printf("%-44s -> %-18s %-24s %s\n", row.what.c_str(),
                absl::StatusCodeToString(s.code()).c_str(), ErrorReason(s).c_str(),
                std::string(s.message()).substr(0, 110).c_str());
  }
  // The reused request_id's answer names the job it belongs to.
  const auto reused = client.CreatePlanJob(model, other, "plan-7").status();
  EXPECT_EQ(ErrorMetadata(reused)["job"], first->name());
  // The same request again is the same job.
  auto retry = client.CreatePlanJob(model, Greedy(), "plan-7");
  ASSERT_TRUE(retry.ok()) << retry.status();
  EXPECT_EQ(retry->name(), first->name());
  // None of the refused uploads left a file or a model; a digest in capitals is a digest.
  EXPECT_EQ(FilesUnder(data + "/uploads"), uploads_before);
  EXPECT_EQ(client.ListModels("p")->size(), 1u);
  v1::UploadHeader upper = Header("p", "building.obj", obj);
  upper.set_sha256(absl::AsciiStrToUpper(Sha256Hex(obj)));
  EXPECT_TRUE(stubs.Upload(upper, obj).ok());
  client.Watch(first->name(), nullptr, 120).IgnoreError();
}

TEST(ApiContract, PageTokensAreOpaqueBoundToTheirListAndSurviveDeletes) {
  Server server(testing_util::FreshDir("api_pages"), {"--workers", "2"});
  const Stubs stubs(server.address());
  // Small models: listing, not converting, is under test (the sample building, as OBJ bytes).
  const std::string obj = ReadFile(kModel);
  std::vector<std::string> names;
  for (int i = 0; i < 5; ++i) {
    v1::Model m;
    ASSERT_TRUE(stubs.Upload(Header("a", absl::StrCat("b", i, ".obj"), obj), obj, &m).ok());
    names.push_back(m.name());
  }
  v1::Model in_b;
  ASSERT_TRUE(stubs.Upload(Header("b", "b.obj", obj), obj, &in_b).ok());

  // Three pages of 2, 2, 1, in creation order, and each token opaque.
  std::vector<std::string> listed, tokens;
  std::string token;
  do {
    auto page = stubs.ListModels("a", 2, token);
    ASSERT_TRUE(page.ok()) << page.status();
    for (const auto& m : page->models()) listed.push_back(m.name());
    token = page->next_page_token();
    if (!token.empty()) tokens.push_back(token);
  } while (!token.empty() && listed.size() < 10);
  EXPECT_EQ(listed, names);
  ASSERT_EQ(tokens.size(), 2u);
  for (const auto& t : tokens) {
    EXPECT_EQ(t.find_first_not_of("0123456789"), 0u) << "not a bare offset: " << t;
  }
  // A token of project a is refused in project b, a changed one anywhere.
  auto elsewhere = stubs.ListModels("b", 2, tokens[0]);
  EXPECT_EQ(elsewhere.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ErrorReason(elsewhere.status()), "INVALID_PAGE_TOKEN");
  std::string changed = tokens[0];
  changed[changed.size() / 2] = changed[changed.size() / 2] == 'A' ? 'B' : 'A';
  EXPECT_EQ(ErrorReason(stubs.ListModels("a", 2, changed).status()), "INVALID_PAGE_TOKEN");
  // Sizes: 0 is the default (all 5 here), above the maximum is the maximum.
  EXPECT_EQ(stubs.ListModels("a", 0, "")->models_size(), 5);
  EXPECT_EQ(stubs.ListModels("a", 1 << 30, "")->models_size(), 5);
  // The token names where the page ended, not an offset: deleting a listed model moves
  // nothing into or out of the next page.
  auto page1 = stubs.ListModels("a", 2, "");
  ASSERT_TRUE(page1.ok());
  ASSERT_TRUE(RemoteClient(server.address()).DeleteModel(names[0]).ok());
  auto page2 = stubs.ListModels("a", 2, page1->next_page_token());
  ASSERT_TRUE(page2.ok()) << page2.status();
  ASSERT_EQ(page2->models_size(), 2);
  EXPECT_EQ(page2->models(0).name(), names[2]);
  EXPECT_EQ(page2->models(1).name(), names[3]);

  // Jobs: a token is bound to the state filter it was made with.
  RemoteClient client(server.address());
  ASSERT_EQ(client.WaitForModel(names[1], 120)->state(), v1::Model::READY);
  for (int i = 0; i < 2; ++i) ASSERT_TRUE(client.CreatePlanJob(names[1], Greedy()).ok());
  auto jobs = stubs.ListJobs("a", v1::Job::STATE_UNSPECIFIED, 1, "");
  ASSERT_TRUE(jobs.ok()) << jobs.status();
  ASSERT_FALSE(jobs->next_page_token().empty());
  auto filtered = stubs.ListJobs("a", v1::Job::SUCCEEDED, 1, jobs->next_page_token());
  EXPECT_EQ(ErrorReason(filtered.status()), "INVALID_PAGE_TOKEN") << filtered.status();
  auto rest = stubs.ListJobs("a", v1::Job::STATE_UNSPECIFIED, 1, jobs->next_page_token());
  ASSERT_TRUE(rest.ok()) << rest.status();
  ASSERT_EQ(rest->jobs_size(), 1);
  EXPECT_NE(rest->jobs(0).name(), jobs->jobs(0).name());
}

size_t StoredUploads(const std::string& data) { return FilesUnder(data + "/uploads/sha256"); }

TEST(ApiContract, UploadRetriesAnswerTheFirstModelAndIdenticalBytesAreStoredOnce) {
  const std::string data = testing_util::FreshDir("api_uploads");
  Server server(data, {"--converters", "1"});
  const Stubs stubs(server.address());
  const std::string obj = ReadFile(kModel);
  v1::UploadHeader first = Header("p", "building.obj", obj);
  first.set_request_id("upload-1");
  first.set_sha256(Sha256Hex(obj));
  v1::Model a;
  ASSERT_TRUE(stubs.Upload(first, obj, &a).ok());
  // Retries: with the digest (answered on the header), without it (after the bytes), and four
  // at once: all the first model.
  v1::Model again;
  ASSERT_TRUE(stubs.Upload(first, obj, &again).ok());
  EXPECT_EQ(again.name(), a.name());
  v1::UploadHeader no_digest = first;
  no_digest.clear_sha256();
  ASSERT_TRUE(stubs.Upload(no_digest, obj, &again).ok());
  EXPECT_EQ(again.name(), a.name());
  std::vector<std::string> names(4);
  std::vector<std::thread> threads;
  v1::UploadHeader concurrent = Header("p", "building.obj", obj);
  concurrent.set_request_id("upload-2");
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&, i] {
      v1::Model m;
      const Stubs own(server.address());
      names[i] = own.Upload(concurrent, obj, &m).ok() ? m.name() : "failed";
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(std::set<std::string>(names.begin(), names.end()).size(), 1u) << names[0];
  EXPECT_NE(names[0], "failed");
  EXPECT_EQ(RemoteClient(server.address()).ListModels("p")->size(), 2u);

  // The key with another upload: refused, naming the model it belongs to.
  v1::UploadHeader other_robot = first;
  other_robot.set_robot("asterix");
  const std::string grid = "v 0 0 0\nv 10 0 0\nv 0 10 0\nf 1 2 3\n";
  v1::UploadHeader other_bytes = Header("p", "building.obj", grid);
  other_bytes.set_request_id("upload-1");
  for (const auto& [what, status] : std::vector<std::pair<std::string, absl::Status>>{
           {"another robot", stubs.Upload(other_robot, obj)},
           {"other bytes", stubs.Upload(other_bytes, grid)}}) {
    EXPECT_EQ(status.code(), absl::StatusCode::kAlreadyExists) << what << ": " << status;
    EXPECT_EQ(ErrorReason(status), "REQUEST_ID_REUSED") << what;
    EXPECT_EQ(ErrorFields(status), std::vector<std::string>{"header.request_id"}) << what;
    EXPECT_EQ(ErrorMetadata(status)["model"], a.name()) << what;
  }

  // The same bytes seven more times, in two projects: seven models, one stored file.
  std::vector<std::string> copies{a.name(), names[0]};
  for (int i = 0; i < 7; ++i) {
    v1::Model m;
    ASSERT_TRUE(stubs.Upload(Header(i % 2 ? "q" : "p", "b.obj", obj), obj, &m).ok());
    copies.push_back(m.name());
  }
  EXPECT_EQ(StoredUploads(data), 1u);
  RemoteClient client(server.address());
  for (const auto& name : copies) {
    EXPECT_EQ(client.WaitForModel(name, 120)->state(), v1::Model::READY) << name;
  }
  // The file stays while a model uses it and goes with the last.
  for (size_t i = 0; i + 1 < copies.size(); ++i) ASSERT_TRUE(client.DeleteModel(copies[i]).ok());
  EXPECT_EQ(StoredUploads(data), 1u);
  ASSERT_TRUE(client.DeleteModel(copies.back()).ok());
  EXPECT_EQ(StoredUploads(data), 0u);
}

TEST(ApiContract, ProfilesHealthPerServiceDeleteJobAndTimestamps) {
  Server server(testing_util::FreshDir("api_more"), {"--workers", "1"});
  auto channel = grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials());
  // The profiles with their fields.
  auto profiles = v1::ProfileService::NewStub(channel);
  {
    grpc::ClientContext ctx;
    v1::ListRobotProfilesResponse robots;
    ASSERT_TRUE(profiles->ListRobotProfiles(&ctx, {}, &robots).ok());
    std::set<std::string> names;
    for (const auto& r : robots.profiles()) {
      names.insert(r.name());
      EXPECT_GT(r.radius_m(), 0) << r.name();
      EXPECT_GT(r.max_slope_deg(), 0) << r.name();
    }
    EXPECT_TRUE(names.count("spot") && names.count("asterix")) << robots.ShortDebugString();
    grpc::ClientContext ctx2;
    v1::ListSensorProfilesResponse sensors;
    ASSERT_TRUE(profiles->ListSensorProfiles(&ctx2, {}, &sensors).ok());
    names.clear();
    for (const auto& p : sensors.profiles()) {
      names.insert(p.name());
      EXPECT_GT(p.max_range_m(), p.min_range_m()) << p.name();
    }
    EXPECT_TRUE(names.count("vlp16") && names.count("camera360")) << sensors.ShortDebugString();
  }
  // Health by service name.
  auto health = grpc::health::v1::Health::NewStub(channel);
  for (const auto& [service, want] : std::vector<std::pair<std::string, grpc::StatusCode>>{
           {"", grpc::StatusCode::OK},
           {"covplan.v1.ModelService", grpc::StatusCode::OK},
           {"covplan.v1.PlanningService", grpc::StatusCode::OK},
           {"covplan.v1.ExecutionService", grpc::StatusCode::OK},
           {"covplan.v1.ProfileService", grpc::StatusCode::OK},
           {"covplan.v1.NoSuchService", grpc::StatusCode::NOT_FOUND}}) {
    grpc::ClientContext ctx;
    grpc::health::v1::HealthCheckRequest req;
    req.set_service(service);
    grpc::health::v1::HealthCheckResponse res;
    const grpc::Status s = health->Check(&ctx, req, &res);
    EXPECT_EQ(s.error_code(), want) << service;
    if (s.ok()) {
      EXPECT_EQ(res.status(), grpc::health::v1::HealthCheckResponse::SERVING) << service;
    }
  }

  RemoteClient client(server.address());
  auto m = client.Upload("p", kModel);
  ASSERT_TRUE(m.ok()) << m.status();
  ASSERT_EQ(client.WaitForModel(m->name(), 120)->state(), v1::Model::READY);
  EXPECT_EQ(google::protobuf::util::TimeUtil::TimestampToMilliseconds(
                client.GetModel(m->name())->create_time()),
            m->create_time_unix_ms());
  auto job = client.CreatePlanJob(m->name(), Greedy(), "plan-a");
  ASSERT_TRUE(job.ok()) << job.status();
  EXPECT_EQ(google::protobuf::util::TimeUtil::TimestampToMilliseconds(job->create_time()),
            job->create_time_unix_ms());
  EXPECT_FALSE(job->has_end_time());
  auto running = client.DeleteJob(job->name());
  if (!running.ok()) {  // unless it finished already
    EXPECT_EQ(ErrorReason(running), "JOB_NOT_FINISHED") << running;
  }
  auto done = client.Watch(job->name(), nullptr, 120);
  ASSERT_TRUE(done.ok() && done->state() == v1::Job::SUCCEEDED) << done.status();
  EXPECT_EQ(google::protobuf::util::TimeUtil::TimestampToMilliseconds(done->end_time()),
            done->end_time_unix_ms());

  // A robot driving the plan keeps it.
  auto execution = v1::ExecutionService::NewStub(channel);
  grpc::ClientContext robot_ctx;
  auto stream = execution->Execute(&robot_ctx);
  v1::RobotUpdate hello;
  hello.set_job(job->name());
  hello.set_robot("spot-1");
  hello.set_sequence(1);
  *hello.mutable_position() = Greedy().start();
  ASSERT_TRUE(stream->Write(hello));
  v1::ExecutionEvent event;
  ASSERT_TRUE(stream->Read(&event)) << "no answer to the robot";
  auto in_use = client.DeleteJob(job->name());
  EXPECT_EQ(in_use.code(), absl::StatusCode::kFailedPrecondition) << in_use;
  EXPECT_EQ(ErrorReason(in_use), "JOB_IN_USE") << in_use;
  stream->WritesDone();
  robot_ctx.TryCancel();
  (void)stream->Finish();
  // Sessions stay in memory until idle; a server restart leaves only stored ones, which do not
  // hold the plan.
  server.Stop(SIGTERM);
  server.Start();
  RemoteClient after(server.address());
  ASSERT_TRUE(after.DeleteJob(job->name()).ok());
  EXPECT_EQ(ErrorReason(after.GetJob(job->name()).status()), "JOB_NOT_FOUND");
  EXPECT_EQ(after.GetPlan(job->name()).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(ErrorReason(after.DeleteJob(job->name())), "JOB_NOT_FOUND");
  // Its request_id is free for another request.
  v1::PlanOptions other = Greedy();
  other.set_overlap_factor(1.5);
  auto reused = after.CreatePlanJob(m->name(), other, "plan-a");
  ASSERT_TRUE(reused.ok()) << reused.status();
  EXPECT_NE(reused->name(), job->name());
  after.Watch(reused->name(), nullptr, 120).IgnoreError();
}

TEST(ApiContract, AJobEndedByAShutdownSaysSoAndACancelSaysItWasAsked) {
  Server server(testing_util::FreshDir("api_shutdown"), {"--workers", "1"});
  RemoteClient client(server.address());
  auto m = client.Upload("p", kModel);
  ASSERT_TRUE(m.ok()) << m.status();
  ASSERT_EQ(client.WaitForModel(m->name(), 120)->state(), v1::Model::READY);
  // A long job (a fine candidate grid) running and one queued behind it.
  v1::PlanOptions slow = Greedy();
  slow.set_candidate_spacing_m(0.15);
  auto running = client.CreatePlanJob(m->name(), slow);
  ASSERT_TRUE(running.ok()) << running.status();
  auto queued = client.CreatePlanJob(m->name(), slow);
  ASSERT_TRUE(queued.ok()) << queued.status();
  auto cancelled = client.CreatePlanJob(m->name(), slow);
  ASSERT_TRUE(cancelled.ok()) << cancelled.status();
  ASSERT_TRUE(client.CancelJob(cancelled->name()).ok());
  // A job cancelled while queued is finished at once: deleted at once, out of the quota.
  auto gone = client.CreatePlanJob(m->name(), slow);
  ASSERT_TRUE(gone.ok()) << gone.status();
  ASSERT_TRUE(client.CancelJob(gone->name()).ok());
  auto deleted = client.DeleteJob(gone->name());
  EXPECT_TRUE(deleted.ok()) << deleted;
  EXPECT_EQ(ErrorReason(client.GetJob(gone->name()).status()), "JOB_NOT_FOUND");
  for (int i = 0; i < 600 && client.GetJob(running->name())->state() != v1::Job::RUNNING; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  server.Stop(SIGTERM);
  server.Start();
  RemoteClient again(server.address());
  for (const auto& name : {running->name(), queued->name()}) {
    auto job = again.GetJob(name);
    ASSERT_TRUE(job.ok()) << job.status();
    EXPECT_EQ(job->state(), v1::Job::CANCELLED) << name;
    EXPECT_EQ(job->cancel_reason(), v1::Job::SERVER_SHUTDOWN) << name;
    EXPECT_EQ(job->error_code(), static_cast<int>(absl::StatusCode::kUnavailable));
    EXPECT_NE(job->error().find("shut down"), std::string::npos) << job->error();
  }
  auto by_request = again.GetJob(cancelled->name());
  ASSERT_TRUE(by_request.ok());
  EXPECT_EQ(by_request->state(), v1::Job::CANCELLED);
  EXPECT_EQ(by_request->cancel_reason(), v1::Job::CANCELLED_BY_REQUEST);
  EXPECT_EQ(by_request->error_code(), static_cast<int>(absl::StatusCode::kCancelled));
}

}  // namespace
}  // namespace covplan
