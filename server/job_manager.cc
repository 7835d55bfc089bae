#include "server/job_manager.h"

#include <google/protobuf/util/message_differencer.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <random>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/plan/plan_map.h"
#include "core/plan/plan_options.h"
#include "core/plan/sweep.h"
#include "core/util/file_io.h"
#include "core/util/stages.h"
#include "core/util/utf8.h"
#include "server/api_error.h"
#include "server/log.h"
#include "server/metrics.h"
#include "server/resource_names.h"

namespace covplan::server {
namespace {

absl::Status ShuttingDown() {
  return WithReason(absl::UnavailableError("the server is shutting down; retry on another replica "
                                           "or once it is back"),
                    "SHUTTING_DOWN");
}

// A job ended CANCELLED for `reason` (its error says why, in words and as a code).
void EndCancelled(v1::Job& j, int reason_value) {
  const auto reason = static_cast<v1::Job::CancelReason>(reason_value);
  j.set_state(v1::Job::CANCELLED);
  j.set_stage("cancelled");
  j.set_end_time_unix_ms(NowMs());
  j.set_cancel_reason(reason);
  const std::string where = j.error().empty() ? "" : " (" + j.error() + ")";  // the stage
  if (reason == v1::Job::SERVER_SHUTDOWN) {
    j.set_error("the server shut down while the job was " +
                std::string(j.start_time_unix_ms() ? "running" : "queued") + where +
                "; create it again (a new request_id)");
    j.set_error_code(static_cast<int>(absl::StatusCode::kUnavailable));
  } else if (reason == v1::Job::CANCELLED_BY_REQUEST) {
    j.set_error("cancelled by CancelJob" + where);
    j.set_error_code(static_cast<int>(absl::StatusCode::kCancelled));
  }
}

}  // namespace

std::string DefaultReplicaId() {
  std::random_device random;  // an id, not a plan's choice: no seed
  return absl::StrFormat("%s-%d-%04x", HostName(), static_cast<int>(getpid()), random() & 0xffff);
}

JobManager::JobManager(JobStore* store, ModelManager* models, JobLimits limits)
    : store_(store),
      models_(models),
      limits_(limits),
      replica_id_(limits.replica_id.empty() ? DefaultReplicaId() : limits.replica_id) {
  if (!limits_.shared_store) {
    // Alone on the store: what is unfinished belonged to the last process, which was killed.
    for (auto job : store_->ListJobs("", v1::Job::STATE_UNSPECIFIED)) {
      if (!Terminal(job.state())) {
        job.set_state(v1::Job::FAILED);
        job.set_error("server restarted while the job was " +
                      std::string(job.start_time_unix_ms() ? "running" : "queued"));
        job.set_error_code(static_cast<int>(absl::StatusCode::kAborted));
        job.set_end_time_unix_ms(NowMs());
        (void)store_->PutJob(job);
      }
    }
  }
  for (int i = 0; i < std::max(1, limits.workers); ++i) {
    workers_.emplace_back([this] { Worker(); });
  }
  lease_thread_ = std::thread([this] { RenewLeases(); });
}

JobManager::~JobManager() { Shutdown(); }

size_t JobManager::running_count() {
  std::lock_guard<std::mutex> lock(mu_);
  return live_.size();
}

void JobManager::Shutdown() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_) return;
    stopping_ = true;
    for (auto& [name, live] : live_) {
      if (!live->cancel) {  // a CancelJob stands
        if (limits_.shared_store) {
          live->release = true;  // another replica runs it
        } else {
          live->cancel_reason = v1::Job::SERVER_SHUTDOWN;
        }
      }
      live->cancel = true;
    }
  }
  work_cv_.notify_all();
  for (auto& w : workers_) w.join();
  {
    std::lock_guard<std::mutex> lock(mu_);
    leases_stopping_ = true;
  }
  lease_cv_.notify_all();
  if (lease_thread_.joinable()) lease_thread_.join();
  change_cv_.notify_all();
  if (limits_.shared_store) return;  // the queue is the other replicas' too
  // Alone: the jobs still queued end now, as cancelled by the shutdown (not left QUEUED for the
  // next start to fail).
  for (auto job : store_->ListJobs("", v1::Job::QUEUED)) {
    EndCancelled(job, v1::Job::SERVER_SHUTDOWN);
    (void)store_->EndQueuedJob(job);
  }
}

absl::StatusOr<v1::Job> JobManager::CreateSweep(const v1::CreateSweepRequest& r) {
  if (auto s = CheckSweepSize(r.axes()); !s.ok()) {
    return FieldError("axes", absl::StrCat("axes: ", s.message()), "INVALID_SWEEP_AXES");
  }
  v1::CreatePlanJobRequest plan;
  plan.set_model(r.model());
  *plan.mutable_options() = r.base();
  plan.set_request_id(r.request_id());
  return Create(plan, &r.axes());
}

absl::Status JobManager::CheckRequest(const std::string& model, const v1::PlanOptions& options,
                                      const v1::SweepAxes* sweep) {
  auto bundle = models_->Bundle(model);
  if (!bundle.ok()) return bundle.status();
  // Every combination of a sweep must be valid; the smallest spacing costs the most.
  std::vector<v1::PlanOptions> variants{options};
  if (sweep != nullptr) {
    for (double spacing : sweep->candidate_spacing_m()) {
      variants.push_back(options);
      variants.back().set_candidate_spacing_m(spacing);
    }
    for (const auto& selector : sweep->selector()) {
      variants.push_back(options);
      variants.back().set_selector(selector);
    }
    for (const auto& tsp : sweep->tsp()) {
      variants.push_back(options);
      variants.back().set_tsp(tsp);
    }
    for (double overlap : sweep->overlap_factor()) {
      variants.push_back(options);
      variants.back().set_overlap_factor(overlap);
    }
  }
  for (const auto& o : variants) {
    auto request = ToPlanRequest(o, **bundle, /*profile_names_only=*/true);
    if (!request.ok()) return request.status();
    auto estimate = EstimatePlan(*request, **bundle);
    if (!estimate.ok()) return estimate.status();
    if (auto s = CheckPlanSize(*estimate, limits_.max_candidate_target_pairs,
                               "this server's --max-candidate-target-pairs",
                               "a larger options.candidate_spacing_m or a smaller target");
        !s.ok()) {
      return s;
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<v1::Job> JobManager::Create(const v1::CreatePlanJobRequest& r) {
  return Create(r, nullptr);
}

absl::StatusOr<v1::Job> JobManager::Create(const v1::CreatePlanJobRequest& r,
                                           const v1::SweepAxes* sweep) {
  if (auto s = CheckName(r.model(), {"models"}, "model"); !s.ok()) return s;
  const std::string project = ProjectOf(r.model());
  if (r.request_id().size() > kMaxRequestIdBytes) {
    return FieldError("request_id",
                      absl::StrFormat("request_id is %d bytes; at most %d (a UUID is 36)",
                                      r.request_id().size(), kMaxRequestIdBytes),
                      "REQUEST_ID_TOO_LONG");
  }
  if (!r.request_id().empty()) {  // idempotent retries
    auto existing = store_->FindJobByRequestId(project, r.request_id());
    if (existing.ok()) return Retried(*existing, r, sweep);
  }
  auto model = models_->Get(r.model());
  if (!model.ok()) {
    return model.status().code() == absl::StatusCode::kNotFound
               ? WithReason(model.status(), "MODEL_NOT_FOUND", {{"name", r.model()}})
               : model.status();
  }
  if (model->state() != v1::Model::READY) {
    return WithReason(
        absl::FailedPreconditionError(absl::StrFormat(
            "model %s is %s, not READY%s", r.model(), v1::Model::State_Name(model->state()),
            model->failure_reason().empty() ? "" : ": " + model->failure_reason())),
        "MODEL_NOT_READY",
        {{"model", r.model()}, {"state", v1::Model::State_Name(model->state())}});
  }
  if (auto s = CheckRequest(r.model(), r.options(), sweep); !s.ok()) {
    if (s.code() == absl::StatusCode::kInvalidArgument) {
      return WithReason(WithField(s, sweep != nullptr ? "base" : "options"),
                        "INVALID_PLAN_OPTIONS");
    }
    if (s.code() == absl::StatusCode::kResourceExhausted) return WithReason(s, "PLAN_TOO_LARGE");
    return s;
  }
  static std::atomic<uint64_t> counter{0};
  auto live = std::make_shared<Live>();
  v1::Job& job = live->job;
  job.set_name(
      absl::StrFormat("projects/%s/jobs/j%x%03x", project, NowMs(), counter.fetch_add(1) & 0xfff));
  job.set_project_id(project);
  job.set_model(r.model());
  job.set_state(v1::Job::QUEUED);
  job.set_stage("queued");
  job.set_create_time_unix_ms(NowMs());
  *job.mutable_options() = r.options();
  job.set_request_id(r.request_id());
  if (sweep != nullptr) *job.mutable_sweep_axes() = *sweep;
  // Creations one at a time (the job store is written without mu_, so jobs run and are
  // watched meanwhile): concurrent retries with one request_id all got past the lookup above;
  // the first to get here creates the job, the others answer with it.
  std::lock_guard<std::mutex> creating(create_mu_);
  if (!r.request_id().empty()) {
    auto existing = store_->FindJobByRequestId(project, r.request_id());
    if (existing.ok()) return Retried(*existing, r, sweep);
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_) return ShuttingDown();
  }
  // The quotas count the store's jobs: every replica's (replicas creating at once may each pass
  // the last free place: one job over per other replica, at most).
  auto active = store_->CountActiveJobs(project);
  if (!active.ok()) return active.status();
  if (active->project_queued_or_running >= limits_.max_jobs_per_project) {
    return WithReason(absl::ResourceExhaustedError(
                          absl::StrFormat("project %s has %d jobs queued or running, its quota "
                                          "(--max-jobs-per-project); retry when one has finished",
                                          project, active->project_queued_or_running)),
                      "PROJECT_JOB_QUOTA_EXCEEDED");
  }
  if (active->queued >= limits_.queue_capacity) {
    return WithReason(absl::ResourceExhaustedError(absl::StrFormat(
                          "the job queue is full (%d jobs waiting); retry later", active->queued)),
                      "QUEUE_FULL");
  }
  if (auto s = store_->PutJob(job); !s.ok()) {
    // The same request_id created meanwhile on another replica (the store's unique index).
    if (absl::IsAlreadyExists(s) && !r.request_id().empty()) {
      auto existing = store_->FindJobByRequestId(project, r.request_id());
      if (existing.ok()) return Retried(*existing, r, sweep);
    }
    return s;
  }
  std::unique_lock<std::mutex> lock(mu_);
  if (stopping_ && !limits_.shared_store) {
    // Never to be run here: not left QUEUED in the store holding its request_id.
    lock.unlock();
    (void)store_->DeleteJob(job.name());
    return ShuttingDown();
  }
  ++wakeups_;
  work_cv_.notify_one();
  return job;
}

absl::StatusOr<v1::Job> JobManager::Retried(const v1::Job& existing,
                                            const v1::CreatePlanJobRequest& r,
                                            const v1::SweepAxes* sweep) {
  // A retry is the same request: the same kind, model, options and sweep axes (AIP-155).
  std::string differs;
  if (existing.has_sweep_axes() != (sweep != nullptr)) {
    differs = existing.has_sweep_axes() ? "it made a sweep" : "it made a plan job, not a sweep";
  } else if (existing.model() != r.model()) {
    differs = "its model was " + existing.model();
  } else if (!google::protobuf::util::MessageDifferencer::Equals(existing.options(), r.options())) {
    differs = sweep != nullptr ? "its base options differ" : "its options differ";
  } else if (sweep != nullptr &&
             !google::protobuf::util::MessageDifferencer::Equals(existing.sweep_axes(), *sweep)) {
    differs = "its sweep axes differ";
  }
  if (differs.empty()) return Get(existing.name());
  return RequestIdReused("request_id", r.request_id(), "job", existing.name(), differs);
}

absl::StatusOr<v1::Job> JobManager::Get(const std::string& name) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = live_.find(name);
    if (it != live_.end()) return it->second->job;
  }
  return store_->GetJob(name);
}

absl::StatusOr<v1::Job> JobManager::Cancel(const std::string& name) {
  for (int attempt = 0;; ++attempt) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (auto it = live_.find(name); it != live_.end()) {  // running here
        Live& live = *it->second;
        if (!live.cancel) live.cancel_reason = v1::Job::CANCELLED_BY_REQUEST;
        live.cancel = true;
        return live.job;
      }
    }
    auto job = store_->GetJob(name);
    if (!job.ok()) return job.status();
    if (Terminal(job->state())) return *job;  // already finished: cancelling is a no-op
    if (job->state() == v1::Job::QUEUED) {    // never started: cancelled right away
      v1::Job ended = *job;
      EndCancelled(ended, v1::Job::CANCELLED_BY_REQUEST);
      const absl::Status s = store_->EndQueuedJob(ended);
      if (s.ok()) {
        change_cv_.notify_all();
        return ended;
      }
      if (!absl::IsFailedPrecondition(s)) return s;
      if (attempt < 3) continue;  // claimed meanwhile: cancel it where it runs
    }
    // Running on another replica (or claimed here just now): its lease renewal hears of it.
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (live_.count(name) && attempt < 3) continue;
    }
    const absl::Status s = store_->RequestCancel(name);
    if (absl::IsNotFound(s)) {  // it ended meanwhile (or was deleted: then NOT_FOUND)
      if (attempt < 3) continue;
      return store_->GetJob(name);
    }
    if (!s.ok()) return s;
    return store_->GetJob(name);
  }
}

absl::Status JobManager::Delete(const std::string& name) {
  std::lock_guard<std::mutex> creating(create_mu_);  // no retry of its request_id meanwhile
  auto job = Get(name);
  if (!job.ok()) return job.status();
  if (!Terminal(job->state())) {
    return WithReason(
        absl::FailedPreconditionError("job " + name + " is " + v1::Job::State_Name(job->state()) +
                                      "; cancel it (CancelJob) before deleting it"),
        "JOB_NOT_FINISHED", {{"state", v1::Job::State_Name(job->state())}});
  }
  return store_->DeleteJob(name);
}

namespace {
// A version for a job read from the store: its message's hash, with the top bit set so that it
// never equals a running job's counter.
uint64_t StoredVersion(const v1::Job& job) {
  return std::hash<std::string>{}(job.SerializeAsString()) | (uint64_t{1} << 63);
}
}  // namespace

absl::StatusOr<v1::Job> JobManager::WaitForChange(const std::string& name, uint64_t* version,
                                                  std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    std::unique_lock<std::mutex> lock(mu_);
    if (auto it = live_.find(name); it != live_.end()) {  // running here
      const std::shared_ptr<Live> live = it->second;      // stays valid after the job leaves live_
      const uint64_t seen = (*version >> 63) ? 0 : *version;  // a stored version: show this one
      change_cv_.wait_until(lock, deadline, [&] { return live->version > seen || stopping_; });
      *version = live->version;
      return live->job;
    }
    lock.unlock();
    auto job = store_->GetJob(name);
    if (!job.ok()) return job;
    if (Terminal(job->state())) {
      *version = UINT64_MAX;  // finished: nothing more will change
      return job;
    }
    // Queued, or running on another replica: the store's copy, polled.
    const uint64_t stored = StoredVersion(*job);
    if (stored != *version || std::chrono::steady_clock::now() >= deadline) {
      *version = stored;
      return job;
    }
    lock.lock();
    change_cv_.wait_until(lock,
                          std::min(deadline, std::chrono::steady_clock::now() +
                                                 std::chrono::milliseconds(static_cast<int>(
                                                     std::max(0.05, limits_.poll_s) * 1000))),
                          [&] { return stopping_ || live_.count(name) > 0; });
    if (stopping_) {
      *version = stored;
      return job;
    }
  }
}

JobManager::Snapshot JobManager::Update(Live& live) {
  ++live.version;
  change_cv_.notify_all();
  return Snapshot{live.job, live.version};
}

absl::Status JobManager::Persist(Live& live, const Snapshot& snapshot, const v1::Plan* plan,
                                 const v1::PlanFiles* files) {
  std::lock_guard<std::mutex> lock(live.persist_mu);
  if (snapshot.version <= live.persisted_version) return absl::OkStatus();
  // A store that cannot be written now (a database restarting): progress is written again with
  // the next stage; a job's end is tried for up to 5 s, or its lease would run out and another
  // replica (or the next start) would run it again.
  const int attempts = Terminal(snapshot.job.state()) ? 10 : 1;
  absl::Status stored;
  for (int i = 0; i < attempts; ++i) {
    if (i > 0) std::this_thread::sleep_for(std::chrono::milliseconds(500));
    stored = store_->PutHeldJob(snapshot.job, live.lease, plan, files);
    if (stored.ok()) {
      live.persisted_version = snapshot.version;
      return stored;
    }
    if (absl::IsFailedPrecondition(stored)) break;
  }
  if (absl::IsFailedPrecondition(stored)) {  // another replica holds it now
    live.lost = true;
    live.cancel = true;
  }
  Log(LogLevel::kWarning,
      absl::StrCat("state ", v1::Job::State_Name(snapshot.job.state()),
                   " not stored: ", stored.message()),
      snapshot.job.project_id(), snapshot.job.name());
  return stored;
}

void JobManager::Worker() {
  const auto poll = std::chrono::milliseconds(static_cast<int>(limits_.poll_s * 1000));
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mu_);
      work_cv_.wait_for(lock, poll, [&] { return stopping_ || wakeups_ > 0; });
      if (stopping_) return;
      if (wakeups_ > 0) --wakeups_;
    }
    // Jobs while there are any (other replicas' creations wake no one here: the poll finds them).
    for (;;) {
      {
        std::lock_guard<std::mutex> lock(mu_);
        if (stopping_) return;
      }
      auto claimed =
          store_->ClaimJob(replica_id_, NowMs(), static_cast<int64_t>(limits_.lease_s * 1000));
      if (!claimed.ok()) {
        if (!absl::IsNotFound(claimed.status())) {
          Log(LogLevel::kWarning, "cannot claim jobs: " + std::string(claimed.status().message()));
        }
        break;
      }
      Run(*std::move(claimed));
    }
  }
}

void JobManager::RenewLeases() {
  const auto every = std::chrono::milliseconds(static_cast<int>(limits_.lease_s * 250));
  std::unique_lock<std::mutex> lock(mu_);
  while (!leases_stopping_) {
    lease_cv_.wait_for(lock, every, [&] { return leases_stopping_; });
    if (leases_stopping_ || live_.empty()) continue;
    // The runs here and their leases, as of now: a job claimed while the renewal is on its way
    // is not in it, and not judged by its answer.
    std::map<std::string, std::shared_ptr<Live>> running;
    JobStore::HeldJobs leases;
    for (const auto& [name, live] : live_) {
      if (live->job.state() != v1::Job::RUNNING) continue;
      running[name] = live;
      leases.emplace_back(name, live->lease);
    }
    lock.unlock();
    auto held = store_->RenewLeases(leases, NowMs() + static_cast<int64_t>(limits_.lease_s * 1000));
    lock.lock();
    if (!held.ok()) {
      Log(LogLevel::kWarning, "cannot renew job leases: " + std::string(held.status().message()));
      continue;
    }
    for (auto& [name, live] : running) {
      if (live->cancel) continue;
      const auto it = held->find(name);
      if (it == held->end()) {  // taken over after our lease ran out: stop, write nothing
        Log(LogLevel::kWarning, "lease lost: another replica runs the job now",
            live->job.project_id(), name);
        live->lost = true;
        live->cancel = true;
      } else if (it->second) {  // CancelJob on another replica
        live->cancel_reason = v1::Job::CANCELLED_BY_REQUEST;
        live->cancel = true;
      }
    }
  }
}

void JobManager::Run(JobStore::Claimed claimed) {
  const std::string name = claimed.job.name();
  auto live = std::make_shared<Live>();
  live->job = std::move(claimed.job);
  live->lease = claimed.lease;
  Snapshot started;
  {
    std::lock_guard<std::mutex> lock(mu_);
    // Claimed again while an older run of it is still here (its renewals failed for longer than
    // the lease): that run's lease is gone; it stops and writes nothing.
    if (auto old = live_.find(name); old != live_.end()) {
      old->second->lost = true;
      old->second->cancel = true;
    }
    live_[name] = live;
    if (claimed.cancel_requested) {
      live->cancel_reason = v1::Job::CANCELLED_BY_REQUEST;
      live->cancel = true;
    }
    if (stopping_) {  // claimed as the replica began to stop
      if (limits_.shared_store) {
        live->release = true;
      } else if (!live->cancel) {
        live->cancel_reason = v1::Job::SERVER_SHUTDOWN;
      }
      live->cancel = true;
    }
    started = Update(*live);
    live->persisted_version = started.version;  // the claim stored it
  }
  if (live->job.attempt() > 1) {
    Log(LogLevel::kWarning,
        absl::StrFormat("job taken over from replica %s (its lease ran out): attempt %d, from the "
                        "start",
                        live->job.taken_over_from(), live->job.attempt()),
        live->job.project_id(), name);
  }
  const v1::Job job = started.job;
  // The final state is written to the job store before anyone sees it (a client that saw a job
  // SUCCEEDED finds it so wherever it asks next), then published, then the job leaves live_. A
  // plan's end is written with the plan and its files, in one transaction.
  const auto leave = [&](const v1::Job& j, uint64_t version) {
    std::lock_guard<std::mutex> lock(mu_);
    live->job = j;
    live->version = version;
    change_cv_.notify_all();
    // From now on the store answers (unless this job was claimed here again: that run's).
    if (auto it = live_.find(name); it != live_.end() && it->second == live) live_.erase(it);
  };
  auto finish = [&](v1::Job::State state, const absl::Status& status,
                    const v1::PlanMetrics* metrics, const v1::Plan* plan = nullptr,
                    const v1::PlanFiles* files = nullptr) {
    Snapshot last;
    {
      std::lock_guard<std::mutex> lock(mu_);
      last = Snapshot{live->job, live->version + 1};
    }
    v1::Job& j = last.job;
    if (live->lost) {  // another replica runs it now: nothing of this run is written
      leave(j, last.version);
      return;
    }
    if (live->release && state == v1::Job::CANCELLED &&
        live->cancel_reason != v1::Job::CANCELLED_BY_REQUEST) {  // stopping: back to the queue
      j.set_state(v1::Job::QUEUED);
      j.set_stage("queued");
      j.set_fraction_done(0);
      j.set_stage_fraction_done(0);
      j.set_remaining_s(0);
      const absl::Status released = store_->ReleaseJob(j, live->lease);
      Log(released.ok() ? LogLevel::kInfo : LogLevel::kWarning,
          released.ok() ? "job given back to the queue: this replica is stopping"
                        : "job not given back: " + std::string(released.message()) +
                              " (another replica takes it over when its lease runs out)",
          j.project_id(), name);
      leave(j, last.version);
      return;
    }
    j.set_state(state);
    j.set_stage(v1::Job::State_Name(state));
    j.set_end_time_unix_ms(NowMs());
    j.set_remaining_s(0);
    j.set_stage_items_done(0);
    j.set_stage_items_total(0);
    j.clear_stage_items_unit();
    if (state == v1::Job::SUCCEEDED) {
      j.set_fraction_done(1.0);
      j.set_stage_fraction_done(1.0);
    }
    if (!status.ok()) {
      j.set_error(ToValidUtf8(RedactPaths(std::string(status.message())), 4096));
      j.set_error_code(static_cast<int>(status.code()));
    }
    if (state == v1::Job::CANCELLED) EndCancelled(j, live->cancel_reason);
    if (metrics != nullptr) *j.mutable_metrics() = *metrics;
    absl::Status stored = Persist(*live, last, plan, files);
    if (!stored.ok() && !absl::IsFailedPrecondition(stored) && plan != nullptr) {
      // The plan could not be stored: the job ends FAILED, saying why.
      j.set_state(v1::Job::FAILED);
      j.set_stage(v1::Job::State_Name(v1::Job::FAILED));
      j.clear_metrics();
      j.set_error(ToValidUtf8(RedactPaths(std::string(stored.message())), 4096));
      j.set_error_code(static_cast<int>(stored.code()));
      stored = Persist(*live, last);
    }
    leave(j, last.version);
    if (absl::IsFailedPrecondition(stored)) {  // (not live->lost: a renewal may set it late)
      Log(LogLevel::kWarning,
          "job claimed again meanwhile (its lease ran out); this run's end is "
          "dropped",
          j.project_id(), name);
      return;
    }
    Log(j.state() == v1::Job::SUCCEEDED ? LogLevel::kInfo : LogLevel::kWarning,
        absl::StrFormat("job %s after %.2f s%s", v1::Job::State_Name(j.state()),
                        (j.end_time_unix_ms() - j.start_time_unix_ms()) / 1000.0,
                        j.error().empty() ? "" : ": " + j.error()),
        j.project_id(), name);
  };

  auto bundle = models_->Bundle(job.model());
  if (!bundle.ok()) return finish(v1::Job::FAILED, bundle.status(), nullptr);
  auto request = ToPlanRequest(job.options(), **bundle, /*profile_names_only=*/true);
  if (!request.ok()) return finish(v1::Job::FAILED, request.status(), nullptr);
  request->project_id = job.project_id();
  const bool is_sweep = job.has_sweep_axes();
  // Progress: the stage and its fraction, weighted by the stages' usual cost (core's table).
  Context ctx(nullptr, [this, live](const ProgressReport& r) {
    const std::string_view stage = r.stage;
    const double fraction = r.fraction;
    const double done = stages::PlanFractionDone(stage, fraction);
    std::unique_lock<std::mutex> lock(mu_);
    const bool new_stage = live->job.stage() != stage;
    // Every report updates the job (GetJob reads it); watchers hear of a new stage or 1 % more.
    const bool notify = new_stage || done - live->job.fraction_done() >= 0.01;
    live->job.set_stage(std::string(stage));
    live->job.set_stage_fraction_done(std::clamp(fraction, 0.0, 1.0));
    live->job.set_stage_items_done(static_cast<int64_t>(r.items_done));
    live->job.set_stage_items_total(static_cast<int64_t>(r.items_total));
    live->job.set_stage_items_unit(std::string(r.items_unit));
    // Never backwards: a stage may run twice (the mission objective orders two selections).
    live->job.set_fraction_done(std::max(live->job.fraction_done(), std::min(done, 0.999)));
    const double running_s = (NowMs() - live->job.start_time_unix_ms()) / 1000.0;
    const double f = live->job.fraction_done();
    live->job.set_remaining_s(running_s >= 2.0 && f >= 0.02 ? running_s * (1.0 - f) / f : 0.0);
    if (!notify) return;
    const Snapshot snapshot = Update(*live);
    // Within a stage, watchers here see it; the store (so other replicas' watchers) at most
    // every 2 s, and only with another replica sharing it.
    const bool store =
        new_stage || (limits_.shared_store && NowMs() - live->stored_unix_ms >= 2000);
    if (store) live->stored_unix_ms = NowMs();
    lock.unlock();
    if (store) (void)Persist(*live, snapshot);
  });
  ctx.set_cancel_token(&live->cancel);
  if (is_sweep) {
    auto table = RunSweep(**bundle, job.options(), job.sweep_axes(), ctx);
    if (!table.ok()) {
      const bool cancelled = table.status().code() == absl::StatusCode::kCancelled;
      return finish(cancelled ? v1::Job::CANCELLED : v1::Job::FAILED, table.status(), nullptr);
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      *live->job.mutable_sweep_result() = *table;
    }
    return finish(v1::Job::SUCCEEDED, absl::OkStatus(), nullptr);
  }
  Log(LogLevel::kInfo, "job RUNNING on model " + job.model() + " (replica " + replica_id_ + ")",
      job.project_id(), name);
  auto plan = BuildPlan(**bundle, *request, ctx);
  for (const auto& [stage, seconds] : ctx.timings()) {
    Metrics::Global().ObserveStage(stage, seconds);
  }
  if (plan.ok()) {
    const auto& tested = plan->viewpoints.rewards.stats.tested;
    Metrics::Global().rays_cast.Increment(
        static_cast<double>(tested[static_cast<int>(Check::kOcclusionEmbree)] +
                            tested[static_cast<int>(Check::kOcclusionOctomap)] +
                            plan->viewpoints.rewards.stats.cull_rays));
  }
  if (!plan.ok()) {
    const bool cancelled = plan.status().code() == absl::StatusCode::kCancelled;
    return finish(cancelled ? v1::Job::CANCELLED : v1::Job::FAILED, plan.status(), nullptr);
  }
  v1::PlanFiles files;
  for (auto& [file, bytes] : PlanFiles(**bundle, *plan, /*with_png=*/true)) {
    auto* f = files.add_files();
    f->set_name(file);
    f->set_data(std::move(bytes));
  }
  finish(v1::Job::SUCCEEDED, absl::OkStatus(), &plan->plan.metrics(), &plan->plan, &files);
}

}  // namespace covplan::server
