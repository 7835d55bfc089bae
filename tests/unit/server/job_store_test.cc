// The job store's contract (server/job_store.h), run against both backends: SQLite in a fresh
// file, PostgreSQL in a fresh database of a server the test starts (tests/support/
// postgres_server.h). Then what only PostgreSQL has: replicas migrating at once, a database
// restart under an open store, an unreachable server.
#include "server/job_store.h"

#include <gtest/gtest.h>
#include <libpq-fe.h>

#include <algorithm>
#include <atomic>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "server/store/postgres_job_store.h"
#include "tests/support/postgres_server.h"
#include "tests/support/test_meshes.h"

namespace covplan::server {
namespace {

v1::Model Model(const std::string& project, const std::string& id) {
  v1::Model m;
  m.set_name(absl::StrCat("projects/", project, "/models/", id));
  m.set_project_id(project);
  m.set_state(v1::Model::CONVERTING);
  return m;
}

v1::Job Job(const std::string& project, const std::string& id, int64_t created_ms,
            v1::Job::State state = v1::Job::QUEUED, const std::string& request_id = "") {
  v1::Job j;
  j.set_name(absl::StrCat("projects/", project, "/jobs/", id));
  j.set_project_id(project);
  j.set_state(state);
  j.set_create_time_unix_ms(created_ms);
  j.set_request_id(request_id);
  return j;
}

std::vector<std::string> Names(const std::vector<v1::Model>& models) {
  std::vector<std::string> out;
  for (const auto& m : models) out.push_back(m.name());
  return out;
}
std::vector<std::string> Names(const std::vector<v1::Job>& jobs) {
  std::vector<std::string> out;
  for (const auto& j : jobs) out.push_back(j.name());
  return out;
}

// The parameter: "sqlite" or "postgres". Each test gets a store of its own.
class JobStoreContract : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    if (GetParam() == "sqlite") {
      location_ = absl::StrCat(testing_util::FreshDir("store_" + name.substr(0, name.find('/'))),
                               "/covplan.sqlite");
    } else {
      std::string error;
      testing_util::TestPostgres* pg = testing_util::TestPostgres::Shared(&error);
      ASSERT_NE(pg, nullptr) << error;
      auto uri = pg->NewDatabase("contract_" + name.substr(0, name.find('/')));
      ASSERT_TRUE(uri.ok()) << uri.status();
      location_ = *uri;
    }
    Reopen();
  }
  void Reopen() {
    store_.reset();
    auto opened = JobStore::Open(location_);
    ASSERT_TRUE(opened.ok()) << opened.status();
    store_ = std::move(*opened);
  }
  std::string location_;
  std::unique_ptr<JobStore> store_;
};

TEST_P(JobStoreContract, OpensTheBackendItsLocationNamesAtTheLatestSchema) {
  EXPECT_EQ(store_->backend(), GetParam());
  EXPECT_EQ(store_->schema_version(), JobStore::LatestSchemaVersion());
  EXPECT_EQ(JobStore::IsPostgres(location_), GetParam() == "postgres");
  Reopen();  // opening again changes nothing
  EXPECT_EQ(store_->schema_version(), JobStore::LatestSchemaVersion());
}

TEST_P(JobStoreContract, ModelsAreStoredUpdatedListedByNameBytesAndDeleted) {
  // Names whose order differs between byte order and a natural-language collation.
  for (const std::string& id : std::vector<std::string>{"m_a", "mA", "m-b", "ma", "M0"}) {
    ASSERT_TRUE(
        store_->PutModel(Model("p", id), absl::StrCat("sha256/", id, ".obj"), "{\"id\":1}").ok());
  }
  ASSERT_TRUE(store_->PutModel(Model("q", "other"), "sha256/shared.obj", "{}").ok());
  ASSERT_TRUE(store_->PutModel(Model("q", "other2"), "sha256/shared.obj", "{}").ok());
  EXPECT_EQ(Names(store_->ListModels("p")),
            (std::vector<std::string>{"projects/p/models/M0", "projects/p/models/m-b",
                                      "projects/p/models/mA", "projects/p/models/m_a",
                                      "projects/p/models/ma"}));
  EXPECT_EQ(store_->ListModels("").size(), 7u);
  EXPECT_TRUE(store_->ListModels("nobody").empty());

  v1::Model ready = Model("p", "ma");
  ready.set_state(v1::Model::READY);
  ready.set_size_bytes(1234);
  ASSERT_TRUE(store_->UpdateModel(ready).ok());
  auto back = store_->GetModel("projects/p/models/ma");
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->state(), v1::Model::READY);
  EXPECT_EQ(back->size_bytes(), 1234u);
  auto files = store_->ModelFiles("projects/p/models/ma");
  ASSERT_TRUE(files.ok());
  EXPECT_EQ(files->first, "sha256/ma.obj");
  EXPECT_EQ(files->second, "{\"id\":1}");
  // Put again (a retried upload) replaces the message, keeps the files.
  ASSERT_TRUE(store_->PutModel(Model("p", "ma"), "elsewhere.obj", "{}").ok());
  EXPECT_EQ(store_->GetModel("projects/p/models/ma")->state(), v1::Model::CONVERTING);
  EXPECT_EQ(store_->ModelFiles("projects/p/models/ma")->first, "sha256/ma.obj");

  EXPECT_EQ(store_->CountModelsWithUpload("sha256/shared.obj"), 2);
  EXPECT_EQ(store_->CountModelsWithUpload("sha256/none.obj"), 0);
  ASSERT_TRUE(store_->DeleteModel("projects/q/models/other").ok());
  EXPECT_EQ(store_->CountModelsWithUpload("sha256/shared.obj"), 1);
  EXPECT_TRUE(absl::IsNotFound(store_->DeleteModel("projects/q/models/other")));
  EXPECT_TRUE(absl::IsNotFound(store_->GetModel("projects/q/models/other").status()));
  EXPECT_TRUE(absl::IsNotFound(store_->ModelFiles("projects/q/models/other").status()));
  // A conversion that ends after the delete must not bring the model back.
  EXPECT_TRUE(absl::IsNotFound(store_->UpdateModel(Model("q", "other"))));
  EXPECT_TRUE(absl::IsNotFound(store_->GetModel("projects/q/models/other").status()));
}

TEST_P(JobStoreContract, JobsAreListedByTimeThenNameFilteredAndCounted) {
  ASSERT_TRUE(store_->PutJob(Job("p", "b", 200)).ok());
  ASSERT_TRUE(store_->PutJob(Job("p", "a", 200, v1::Job::RUNNING)).ok());
  ASSERT_TRUE(store_->PutJob(Job("p", "z", 100, v1::Job::SUCCEEDED, "req-1")).ok());
  ASSERT_TRUE(store_->PutJob(Job("q", "c", 50, v1::Job::SUCCEEDED, "req-1")).ok());
  EXPECT_EQ(
      Names(store_->ListJobs("p", v1::Job::STATE_UNSPECIFIED)),
      (std::vector<std::string>{"projects/p/jobs/z", "projects/p/jobs/a", "projects/p/jobs/b"}));
  EXPECT_EQ(Names(store_->ListJobs("", v1::Job::SUCCEEDED)),
            (std::vector<std::string>{"projects/q/jobs/c", "projects/p/jobs/z"}));
  EXPECT_EQ(Names(store_->ListJobs("p", v1::Job::QUEUED)),
            (std::vector<std::string>{"projects/p/jobs/b"}));

  // An update changes state and message, not the create time the list orders by.
  v1::Job done = Job("p", "b", 999, v1::Job::FAILED);
  done.set_error("it failed");
  ASSERT_TRUE(store_->PutJob(done).ok());
  auto back = store_->GetJob("projects/p/jobs/b");
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->state(), v1::Job::FAILED);
  EXPECT_EQ(back->error(), "it failed");
  EXPECT_EQ(Names(store_->ListJobs("p", v1::Job::STATE_UNSPECIFIED)).back(), "projects/p/jobs/b");
  const auto counts = store_->CountJobsByState();
  EXPECT_EQ(counts.at(v1::Job::SUCCEEDED), 2u);
  EXPECT_EQ(counts.at(v1::Job::RUNNING), 1u);
  EXPECT_EQ(counts.at(v1::Job::FAILED), 1u);
  EXPECT_EQ(counts.count(v1::Job::QUEUED), 0u);

  auto found = store_->FindJobByRequestId("p", "req-1");
  ASSERT_TRUE(found.ok()) << found.status();
  EXPECT_EQ(found->name(), "projects/p/jobs/z");
  EXPECT_EQ(store_->FindJobByRequestId("q", "req-1")->name(), "projects/q/jobs/c");
  EXPECT_TRUE(absl::IsNotFound(store_->FindJobByRequestId("p", "req-2").status()));
  EXPECT_TRUE(absl::IsNotFound(store_->GetJob("projects/p/jobs/nope").status()));
}

TEST_P(JobStoreContract, DeletingAJobTakesItsPlanFilesAndSessionsAndNothingElse) {
  for (const std::string& id : std::vector<std::string>{"gone", "kept"}) {
    const std::string job = absl::StrCat("projects/p/jobs/", id);
    ASSERT_TRUE(store_->PutJob(Job("p", id, 1, v1::Job::SUCCEEDED)).ok());
    v1::Plan plan;
    plan.set_project_id("p");
    ASSERT_TRUE(store_->PutPlan(job, plan).ok());
    v1::PlanFiles files;
    files.add_files()->set_name("plan.json");
    ASSERT_TRUE(store_->PutPlanFiles(job, files).ok());
    v1::ExecutionSessionState session;
    session.set_session_id(absl::StrCat("session-", id));
    session.set_job(job);
    ASSERT_TRUE(store_->PutSession(session).ok());
  }
  ASSERT_TRUE(store_->DeleteJob("projects/p/jobs/gone").ok());
  EXPECT_TRUE(absl::IsNotFound(store_->GetJob("projects/p/jobs/gone").status()));
  EXPECT_TRUE(absl::IsNotFound(store_->GetPlan("projects/p/jobs/gone").status()));
  EXPECT_TRUE(absl::IsNotFound(store_->GetPlanFiles("projects/p/jobs/gone").status()));
  EXPECT_TRUE(absl::IsNotFound(store_->GetSession("session-gone").status()));
  EXPECT_TRUE(store_->GetJob("projects/p/jobs/kept").ok());
  EXPECT_TRUE(store_->GetPlan("projects/p/jobs/kept").ok());
  EXPECT_TRUE(store_->GetPlanFiles("projects/p/jobs/kept").ok());
  EXPECT_TRUE(store_->GetSession("session-kept").ok());
  EXPECT_TRUE(absl::IsNotFound(store_->DeleteJob("projects/p/jobs/gone")));
}

TEST_P(JobStoreContract, PlansFilesAndSessionsAreReplacedWholeAndKeepEveryByte) {
  const std::string job = "projects/p/jobs/j";
  // Megabytes with every byte value (NULs included) in a bytes field: the stored message must
  // come back byte for byte.
  std::string bytes(3 << 20, '\0');
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<char>((i * 131) & 0xff);
  v1::PlanFiles files;
  files.add_files()->set_name("plan.glb");
  files.mutable_files(0)->set_data(bytes);
  ASSERT_TRUE(store_->PutPlanFiles(job, files).ok());
  auto back = store_->GetPlanFiles(job);
  ASSERT_TRUE(back.ok()) << back.status();
  ASSERT_EQ(back->files_size(), 1);
  EXPECT_EQ(back->files(0).data(), bytes);
  files.mutable_files(0)->set_data("small");
  ASSERT_TRUE(store_->PutPlanFiles(job, files).ok());
  EXPECT_EQ(store_->GetPlanFiles(job)->files(0).data(), "small");
  v1::Plan plan;
  plan.set_robot("spot");
  ASSERT_TRUE(store_->PutPlan(job, plan).ok());
  plan.set_robot("ugv");
  ASSERT_TRUE(store_->PutPlan(job, plan).ok());
  EXPECT_EQ(store_->GetPlan(job)->robot(), "ugv");

  v1::ExecutionSessionState s;
  s.set_session_id("s1");
  s.set_job(job);
  s.set_last_sequence(7);
  s.add_recorded_targets(3);
  ASSERT_TRUE(store_->PutSession(s).ok());
  s.set_last_sequence(8);
  s.add_recorded_targets(4);
  ASSERT_TRUE(store_->PutSession(s).ok());
  auto session = store_->GetSession("s1");
  ASSERT_TRUE(session.ok()) << session.status();
  EXPECT_EQ(session->last_sequence(), 8u);
  EXPECT_EQ(session->recorded_targets_size(), 2);
  // A replica's older copy (the robot went on on another one) does not overwrite it.
  v1::ExecutionSessionState stale = s;
  stale.set_last_sequence(5);
  stale.clear_recorded_targets();
  ASSERT_TRUE(store_->PutSession(stale).ok());
  EXPECT_EQ(store_->GetSession("s1")->last_sequence(), 8u);
  EXPECT_EQ(store_->GetSession("s1")->recorded_targets_size(), 2);
  EXPECT_TRUE(absl::IsNotFound(store_->GetPlan("projects/p/jobs/other").status()));
}

TEST_P(JobStoreContract, TokensAreUniqueListedPerProjectAndRevoked) {
  TokenRecord t{"tok-b", "p", std::string(64, 'a'), "robot 1", 20, false};
  ASSERT_TRUE(store_->PutToken(t).ok());
  EXPECT_TRUE(absl::IsAlreadyExists(store_->PutToken(t)));
  ASSERT_TRUE(store_->PutToken({"tok-a", "p", std::string(64, 'b'), "", 20, false}).ok());
  ASSERT_TRUE(store_->PutToken({"tok-c", "q", std::string(64, 'c'), "bim", 10, false}).ok());
  std::vector<std::string> ids;
  for (const auto& r : store_->ListTokens("p")) ids.push_back(r.id);
  EXPECT_EQ(ids, (std::vector<std::string>{"tok-a", "tok-b"}));
  EXPECT_EQ(store_->ListTokens("").front().id, "tok-c");
  auto back = store_->GetToken("tok-b");
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->project, "p");
  EXPECT_EQ(back->secret_sha256, std::string(64, 'a'));
  EXPECT_EQ(back->label, "robot 1");
  EXPECT_EQ(back->created_unix_ms, 20);
  EXPECT_FALSE(back->revoked);
  ASSERT_TRUE(store_->RevokeToken("tok-b").ok());
  EXPECT_TRUE(store_->GetToken("tok-b")->revoked);
  EXPECT_TRUE(absl::IsNotFound(store_->RevokeToken("tok-x")));
  EXPECT_TRUE(absl::IsNotFound(store_->GetToken("tok-x").status()));
}

TEST_P(JobStoreContract, ConcurrentWritersLoseNothingAndAReopenedStoreHasIt) {
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  for (int t = 0; t < 6; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 40; ++i) {
        const std::string id = absl::StrCat("t", t, "-", i);
        if (!store_->PutJob(Job("p", id, t * 1000 + i)).ok()) ++failures;
        if (!store_->PutJob(Job("p", id, t * 1000 + i, v1::Job::SUCCEEDED)).ok()) ++failures;
        if (store_->GetJob(absl::StrCat("projects/p/jobs/", id))->state() != v1::Job::SUCCEEDED)
          ++failures;
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(failures.load(), 0);
  Reopen();
  EXPECT_EQ(store_->ListJobs("p", v1::Job::SUCCEEDED).size(), 240u);
}

TEST_P(JobStoreContract, ConversionsAreLeasedAndClaimedOnceTheirLeaseRunsOut) {
  v1::Model pending = Model("p", "held"), ready = Model("p", "ready"),
            orphan = Model("p", "orphan");
  pending.set_state(v1::Model::PENDING);
  ready.set_state(v1::Model::READY);
  ASSERT_TRUE(store_->PutModel(pending, "a.obj", "{}", {"replica-A", 1000}).ok());
  ASSERT_TRUE(store_->PutModel(ready, "b.obj", "{}").ok());
  ASSERT_TRUE(store_->PutModel(orphan, "c.obj", "{}").ok());  // CONVERTING, no lease
  auto claimed = store_->ClaimConversions("replica-B", 500, 100);
  ASSERT_TRUE(claimed.ok()) << claimed.status();
  EXPECT_EQ(*claimed, std::vector<std::string>{"projects/p/models/orphan"});
  EXPECT_TRUE(store_->ClaimConversions("replica-C", 550, 100)->empty());  // both held
  auto held = store_->RenewConversions(
      "replica-A", {"projects/p/models/held", "projects/p/models/orphan"}, 2000);
  ASSERT_TRUE(held.ok()) << held.status();
  EXPECT_EQ(*held, std::set<std::string>{"projects/p/models/held"});
  // Converted: no longer claimable, whatever its lease.
  pending.set_state(v1::Model::READY);
  ASSERT_TRUE(store_->UpdateModel(pending).ok());
  EXPECT_EQ(*store_->ClaimConversions("replica-C", 5000, 100),
            std::vector<std::string>{"projects/p/models/orphan"});
  // Given up (a replica stopping): claimable at once.
  EXPECT_EQ(store_->RenewConversions("replica-C", {"projects/p/models/orphan"}, 0)->size(), 1u);
  EXPECT_EQ(*store_->ClaimConversions("replica-D", 1, 100),
            std::vector<std::string>{"projects/p/models/orphan"});
}

TEST_P(JobStoreContract, JobsAreClaimedOldestFirstLeasedFencedAndTakenOver) {
  ASSERT_TRUE(store_->PutJob(Job("p", "b", 2)).ok());
  ASSERT_TRUE(store_->PutJob(Job("p", "a", 1)).ok());
  ASSERT_TRUE(store_->PutJob(Job("p", "done", 0, v1::Job::SUCCEEDED)).ok());
  EXPECT_EQ(store_->CountActiveJobs("p")->queued, 2u);
  auto a = store_->ClaimJob("replica-A", 1000, 100);
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_EQ(a->job.name(), "projects/p/jobs/a");
  EXPECT_EQ(a->job.state(), v1::Job::RUNNING);
  EXPECT_EQ(a->job.attempt(), 1);
  EXPECT_EQ(a->job.replica(), "replica-A");
  EXPECT_EQ(a->job.start_time_unix_ms(), 1000);
  EXPECT_FALSE(a->cancel_requested);
  EXPECT_EQ(store_->GetJob("projects/p/jobs/a")->state(), v1::Job::RUNNING);  // as stored
  auto b = store_->ClaimJob("replica-B", 1000, 100);
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_EQ(b->job.name(), "projects/p/jobs/b");
  EXPECT_TRUE(absl::IsNotFound(store_->ClaimJob("replica-A", 1050, 100).status()));
  const auto active = store_->CountActiveJobs("p");
  EXPECT_EQ(active->queued, 0u);
  EXPECT_EQ(active->project_queued_or_running, 2u);
  EXPECT_EQ(store_->CountActiveJobs("q")->project_queued_or_running, 0u);

  // A renews (its lease now ends at 1200, B's at 1100); only the holder may write.
  auto held = store_->RenewLeases({{a->job.name(), a->lease}}, 1200);
  ASSERT_TRUE(held.ok()) << held.status();
  EXPECT_EQ(*held, (std::map<std::string, bool>{{"projects/p/jobs/a", false}}));
  v1::Job progress = a->job;
  progress.set_stage("rewards");
  EXPECT_EQ(a->lease, "replica-A#1");
  EXPECT_TRUE(absl::IsFailedPrecondition(store_->PutHeldJob(progress, b->lease)));
  ASSERT_TRUE(store_->PutHeldJob(progress, a->lease).ok());
  EXPECT_EQ(store_->GetJob("projects/p/jobs/a")->stage(), "rewards");

  // At 1150 B's lease has run out, A's not: B's job is taken over (by A), from the start.
  auto taken = store_->ClaimJob("replica-A", 1150, 100);
  ASSERT_TRUE(taken.ok()) << taken.status();
  EXPECT_EQ(taken->job.name(), "projects/p/jobs/b");
  EXPECT_EQ(taken->job.attempt(), 2);
  EXPECT_EQ(taken->job.taken_over_from(), "replica-B");
  EXPECT_EQ(taken->job.replica(), "replica-A");
  v1::Job late = b->job;  // B, back from a pause, cannot write over A's run
  late.set_state(v1::Job::SUCCEEDED);
  v1::Plan plan;
  plan.set_robot("from B");
  EXPECT_TRUE(absl::IsFailedPrecondition(store_->PutHeldJob(late, b->lease, &plan)));
  EXPECT_TRUE(absl::IsNotFound(store_->GetPlan("projects/p/jobs/b").status()));
  EXPECT_TRUE(store_->RenewLeases({{b->job.name(), b->lease}}, 1300)->empty());

  // A's end, with its plan and files, in one write; the job is then claimed by no one.
  v1::Job end = taken->job;
  end.set_state(v1::Job::SUCCEEDED);
  plan.set_robot("from A");
  v1::PlanFiles files;
  files.add_files()->set_name("plan.json");
  ASSERT_TRUE(store_->PutHeldJob(end, taken->lease, &plan, &files).ok());
  EXPECT_EQ(store_->GetPlan("projects/p/jobs/b")->robot(), "from A");
  EXPECT_EQ(store_->GetPlanFiles("projects/p/jobs/b")->files_size(), 1);
  EXPECT_EQ(store_->GetJob("projects/p/jobs/b")->state(), v1::Job::SUCCEEDED);
  EXPECT_TRUE(absl::IsFailedPrecondition(store_->PutHeldJob(end, taken->lease)));  // it ended
  // Nothing else to claim while A's lease on a (to 1200) holds.
  EXPECT_TRUE(absl::IsNotFound(store_->ClaimJob("replica-C", 1160, 100).status()));

  // Given back: QUEUED again, and the next claim counts another attempt.
  v1::Job back = progress;
  back.set_state(v1::Job::QUEUED);
  back.set_stage("queued");
  EXPECT_TRUE(absl::IsFailedPrecondition(store_->ReleaseJob(back, "replica-C#1")));
  ASSERT_TRUE(store_->ReleaseJob(back, a->lease).ok());
  EXPECT_EQ(store_->GetJob("projects/p/jobs/a")->state(), v1::Job::QUEUED);
  auto again = store_->ClaimJob("replica-C", 2000, 100);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->job.name(), "projects/p/jobs/a");
  EXPECT_EQ(again->job.attempt(), 2);
  EXPECT_TRUE(again->job.taken_over_from().empty());  // given back, not taken over
}

TEST_P(JobStoreContract, CancelsReachQueuedAndRunningJobsAndNotFinishedOnes) {
  ASSERT_TRUE(store_->PutJob(Job("p", "queued", 1)).ok());
  ASSERT_TRUE(store_->PutJob(Job("p", "running", 2)).ok());
  ASSERT_TRUE(store_->PutJob(Job("p", "done", 3, v1::Job::SUCCEEDED)).ok());
  // A queued job's cancel request is handed to whoever claims it.
  ASSERT_TRUE(store_->RequestCancel("projects/p/jobs/queued").ok());
  auto claimed = store_->ClaimJob("r", 10, 1000);
  ASSERT_TRUE(claimed.ok());
  EXPECT_EQ(claimed->job.name(), "projects/p/jobs/queued");
  EXPECT_TRUE(claimed->cancel_requested);
  // A running job's, to its owner at the next renewal.
  auto running = store_->ClaimJob("r", 10, 1000);
  ASSERT_TRUE(running.ok());
  EXPECT_FALSE(running->cancel_requested);
  ASSERT_TRUE(store_->RequestCancel("projects/p/jobs/running").ok());
  EXPECT_TRUE(store_->RenewLeases({{running->job.name(), running->lease}}, 2000)
                  ->at("projects/p/jobs/running"));
  // The first claim's lease (to 1010) was not renewed: at 2500 the job is claimed again, by the
  // same replica (its container restarted under the same id, or its renewals failed), and the
  // first run's lease can no longer write it.
  auto again = store_->ClaimJob("r", 2500, 1000);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->job.name(), "projects/p/jobs/queued");
  EXPECT_EQ(again->job.attempt(), 2);
  EXPECT_EQ(again->job.taken_over_from(), "r");
  EXPECT_TRUE(again->cancel_requested);  // still asked
  EXPECT_TRUE(absl::IsFailedPrecondition(store_->PutHeldJob(claimed->job, claimed->lease)));
  EXPECT_TRUE(store_->RenewLeases({{claimed->job.name(), claimed->lease}}, 3000)->empty());
  EXPECT_TRUE(store_->PutHeldJob(again->job, again->lease).ok());
  EXPECT_TRUE(absl::IsNotFound(store_->RequestCancel("projects/p/jobs/done")));
  EXPECT_TRUE(absl::IsNotFound(store_->RequestCancel("projects/p/jobs/none")));
  // A queued job ends CANCELLED only while it is still queued.
  ASSERT_TRUE(store_->PutJob(Job("p", "later", 4)).ok());
  v1::Job cancelled = Job("p", "later", 4, v1::Job::CANCELLED);
  ASSERT_TRUE(store_->EndQueuedJob(cancelled).ok());
  EXPECT_EQ(store_->GetJob("projects/p/jobs/later")->state(), v1::Job::CANCELLED);
  EXPECT_TRUE(absl::IsFailedPrecondition(store_->EndQueuedJob(cancelled)));
  EXPECT_TRUE(
      absl::IsFailedPrecondition(store_->EndQueuedJob(Job("p", "running", 2, v1::Job::CANCELLED))));
}

TEST_P(JobStoreContract, ReplicasClaimingAtOnceRunEveryJobExactlyOnce) {
  constexpr int kJobs = 120, kReplicas = 4;
  for (int i = 0; i < kJobs; ++i)
    ASSERT_TRUE(store_->PutJob(Job("p", absl::StrCat("j", i), i)).ok());
  // Each replica its own connection to the store.
  std::vector<std::unique_ptr<JobStore>> replicas;
  for (int r = 0; r < kReplicas; ++r) {
    auto opened = JobStore::Open(location_);
    ASSERT_TRUE(opened.ok()) << opened.status();
    replicas.push_back(std::move(*opened));
  }
  std::vector<std::vector<std::string>> claimed(kReplicas);
  std::vector<std::thread> threads;
  std::atomic<int> ready{0};
  for (int r = 0; r < kReplicas; ++r) {
    threads.emplace_back([&, r] {
      ++ready;  // all start together: one thread alone could take every job before the others
      while (ready < kReplicas) std::this_thread::yield();
      for (;;) {
        auto c = replicas[r]->ClaimJob(absl::StrCat("replica-", r), 100, 60000);
        if (!c.ok()) break;
        claimed[r].push_back(c->job.name());
        v1::Job end = c->job;
        end.set_state(v1::Job::SUCCEEDED);
        v1::Plan plan;
        if (!replicas[r]->PutHeldJob(end, c->lease, &plan).ok()) break;
      }
    });
  }
  for (auto& t : threads) t.join();
  std::vector<std::string> all;
  for (const auto& c : claimed) all.insert(all.end(), c.begin(), c.end());
  std::sort(all.begin(), all.end());
  EXPECT_EQ(all.size(), static_cast<size_t>(kJobs));
  EXPECT_EQ(std::unique(all.begin(), all.end()), all.end()) << "a job claimed twice";
  EXPECT_EQ(store_->ListJobs("p", v1::Job::SUCCEEDED).size(), static_cast<size_t>(kJobs));
  int replicas_that_worked = 0;
  for (const auto& c : claimed) replicas_that_worked += !c.empty();
  std::printf("claims per replica:");
  for (const auto& c : claimed) std::printf(" %zu", c.size());
  std::printf("\n");
  // SQLite serialises its writers (a replica alone on its file); PostgreSQL's claims skip the
  // rows others hold, so the replicas share the work.
  if (GetParam() == "postgres") {
    EXPECT_GE(replicas_that_worked, 2);
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, JobStoreContract, ::testing::Values("sqlite", "postgres"),
                         [](const auto& info) { return info.param; });

// --- PostgreSQL only ---

class PostgresJobStore : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    pg_ = testing_util::TestPostgres::Shared(&error);
    ASSERT_NE(pg_, nullptr) << error;
  }
  std::string NewDatabase() {
    auto uri = pg_->NewDatabase(std::string("pg_") +
                                ::testing::UnitTest::GetInstance()->current_test_info()->name());
    EXPECT_TRUE(uri.ok()) << uri.status();
    return uri.value_or("");
  }
  testing_util::TestPostgres* pg_ = nullptr;
};

TEST_F(PostgresJobStore, ReplicasStartingAtOnceMigrateTheSchemaOnce) {
  const std::string uri = NewDatabase();
  std::vector<std::thread> replicas;
  std::vector<absl::Status> opened(4);
  std::vector<std::unique_ptr<JobStore>> stores(4);
  for (int i = 0; i < 4; ++i) {
    replicas.emplace_back([&, i] {
      auto s = JobStore::Open(uri);
      opened[i] = s.status();
      if (s.ok()) stores[i] = std::move(*s);
    });
  }
  for (auto& r : replicas) r.join();
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(opened[i].ok()) << "replica " << i << ": " << opened[i];
    EXPECT_EQ(stores[i]->schema_version(), JobStore::LatestSchemaVersion());
  }
  // They share the one store.
  ASSERT_TRUE(stores[0]->PutJob(Job("p", "j", 1)).ok());
  EXPECT_TRUE(stores[3]->GetJob("projects/p/jobs/j").ok());
}

TEST_F(PostgresJobStore, ANewerSchemaIsRefusedAndLeftAlone) {
  const std::string uri = NewDatabase();
  {
    auto s = JobStore::Open(uri);
    ASSERT_TRUE(s.ok()) << s.status();
  }
  // What a newer covplan-server would leave.
  PGconn* conn = PQconnectdb(uri.c_str());
  ASSERT_EQ(PQstatus(conn), CONNECTION_OK) << PQerrorMessage(conn);
  PQclear(PQexec(conn, "UPDATE covplan_schema SET version = 999"));
  auto refused = JobStore::Open(uri);
  EXPECT_TRUE(absl::IsFailedPrecondition(refused.status())) << refused.status();
  EXPECT_NE(refused.status().message().find("schema version 999"), std::string::npos);
  PGresult* r = PQexec(conn, "SELECT version FROM covplan_schema");
  ASSERT_EQ(PQresultStatus(r), PGRES_TUPLES_OK);
  EXPECT_STREQ(PQgetvalue(r, 0, 0), "999");
  PQclear(r);
  PQfinish(conn);
}

TEST_F(PostgresJobStore, AStoreOutlivesARestartOfItsDatabase) {
  auto opened = JobStore::Open(NewDatabase());
  ASSERT_TRUE(opened.ok()) << opened.status();
  JobStore& store = **opened;
  ASSERT_TRUE(store.PutJob(Job("p", "before", 1, v1::Job::SUCCEEDED)).ok());
  ASSERT_TRUE(pg_->Restart().ok());
  // The first write after the restart meets the cut connection: an upsert is sent again on a
  // new one and succeeds.
  ASSERT_TRUE(store.PutJob(Job("p", "after", 2)).ok());
  ASSERT_TRUE(pg_->Restart().ok());
  EXPECT_TRUE(store.GetJob("projects/p/jobs/after").ok());  // a read, the same
  // A delete is not sent twice (a second run would say NotFound): UNAVAILABLE, and the next
  // call works.
  ASSERT_TRUE(pg_->Restart().ok());
  EXPECT_TRUE(absl::IsUnavailable(store.DeleteJob("projects/p/jobs/nope")));
  EXPECT_TRUE(absl::IsNotFound(store.DeleteJob("projects/p/jobs/nope")));
  EXPECT_EQ(store.ListJobs("p", v1::Job::STATE_UNSPECIFIED).size(), 2u);
  EXPECT_EQ(store.GetJob("projects/p/jobs/before")->state(), v1::Job::SUCCEEDED);
}

TEST_F(PostgresJobStore, AnUnreachableServerIsUnavailableAndItsPasswordIsNeverShown) {
  const std::string uri = "postgresql://covplan:s3cret-pw@127.0.0.1:1/covplan?connect_timeout=2";
  auto s = JobStore::Open(uri);
  ASSERT_TRUE(absl::IsUnavailable(s.status())) << s.status();
  EXPECT_EQ(s.status().message().find("s3cret-pw"), std::string::npos) << s.status();
  EXPECT_NE(s.status().message().find("covplan@127.0.0.1:1/covplan"), std::string::npos)
      << s.status();
  EXPECT_EQ(DescribePostgresLocation(uri), "PostgreSQL covplan@127.0.0.1:1/covplan");
  EXPECT_EQ(DescribePostgresLocation("postgresql://h/db"), "PostgreSQL h/db");
}

}  // namespace
}  // namespace covplan::server
