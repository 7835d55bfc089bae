#include "server/job_manager.h"

#include <google/protobuf/util/message_differencer.h>

#include <algorithm>
#include <chrono>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/plan/plan_map.h"
#include "core/plan/plan_options.h"
#include "core/plan/sweep.h"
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

JobManager::JobManager(JobStore* store, ModelManager* models, JobLimits limits)
    : store_(store), models_(models), limits_(limits) {
  const int workers = limits.workers;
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
  for (int i = 0; i < std::max(1, workers); ++i) workers_.emplace_back([this] { Worker(); });
}

JobManager::~JobManager() { Shutdown(); }

void JobManager::Shutdown() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_) return;
    stopping_ = true;
    for (auto& [name, live] : live_) {
      if (!live->cancel) live->cancel_reason = v1::Job::SERVER_SHUTDOWN;  // a CancelJob stands
      live->cancel = true;
    }
  }
  work_cv_.notify_all();
  for (auto& w : workers_) w.join();
  // The jobs still queued end now, as cancelled by the shutdown (not left QUEUED for the next
  // start to fail).
  std::vector<std::pair<std::shared_ptr<Live>, Snapshot>> ended;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto& [name, live] : live_) {
      if (live->job.state() != v1::Job::QUEUED) continue;
      EndCancelled(live->job, live->cancel_reason);
      ended.push_back({live, Update(*live)});
    }
  }
  for (auto& [live, snapshot] : ended) Persist(*live, snapshot);
  change_cv_.notify_all();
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
    size_t active = 0;  // the project's queued and running jobs
    for (const auto& [other, l] : live_) active += l->job.project_id() == project;
    if (active >= limits_.max_jobs_per_project) {
      return WithReason(absl::ResourceExhaustedError(
                            absl::StrFormat("project %s has %d jobs queued or running, its quota "
                                            "(--max-jobs-per-project); retry when one has finished",
                                            project, active)),
                        "PROJECT_JOB_QUOTA_EXCEEDED");
    }
    if (queue_.size() >= limits_.queue_capacity) {
      return WithReason(absl::ResourceExhaustedError(absl::StrFormat(
                            "the job queue is full (%d jobs waiting); retry later", queue_.size())),
                        "QUEUE_FULL");
    }
  }
  // Only creations add jobs, so the quotas checked above still hold.
  if (auto s = store_->PutJob(job); !s.ok()) return s;
  const v1::Job copy = job;
  std::unique_lock<std::mutex> lock(mu_);
  if (stopping_) {
    // Never queued: not left QUEUED in the store holding its request_id.
    lock.unlock();
    (void)store_->DeleteJob(job.name());
    return ShuttingDown();
  }
  queue_.push_back(job.name());
  live_[job.name()] = std::move(live);
  work_cv_.notify_one();
  return copy;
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
  std::unique_lock<std::mutex> lock(mu_);
  auto it = live_.find(name);
  if (it == live_.end()) {
    lock.unlock();
    auto job = store_->GetJob(name);
    if (!job.ok()) return job.status();
    return *job;  // already finished: cancelling is a no-op
  }
  Live& live = *it->second;
  if (!live.cancel) live.cancel_reason = v1::Job::CANCELLED_BY_REQUEST;
  live.cancel = true;
  if (live.job.state() == v1::Job::QUEUED) {  // never started: cancelled right away
    EndCancelled(live.job, live.cancel_reason);
    const Snapshot snapshot = Update(live);
    const std::shared_ptr<Live> keep = it->second;
    queue_.erase(std::remove(queue_.begin(), queue_.end(), name), queue_.end());
    lock.unlock();
    Persist(*keep, snapshot);
    // Stored as ended: it leaves the quotas now, and the store answers for it (DeleteJob too).
    lock.lock();
    live_.erase(name);
    return snapshot.job;
  }
  return live.job;
}

absl::Status JobManager::Delete(const std::string& name) {
  std::lock_guard<std::mutex> creating(create_mu_);  // no retry of its request_id meanwhile
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (auto it = live_.find(name); it != live_.end()) {
      return WithReason(absl::FailedPreconditionError("job " + name + " is " +
                                                      v1::Job::State_Name(it->second->job.state()) +
                                                      "; cancel it (CancelJob) before deleting it"),
                        "JOB_NOT_FINISHED",
                        {{"state", v1::Job::State_Name(it->second->job.state())}});
    }
  }
  return store_->DeleteJob(name);
}

absl::StatusOr<v1::Job> JobManager::WaitForChange(const std::string& name, uint64_t* version,
                                                  std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mu_);
  auto it = live_.find(name);
  if (it == live_.end()) {
    lock.unlock();
    auto job = store_->GetJob(name);
    if (job.ok()) *version = UINT64_MAX;  // finished long ago: nothing more will change
    return job;
  }
  const std::shared_ptr<Live> live = it->second;  // stays valid after the job leaves live_
  change_cv_.wait_for(lock, timeout, [&] { return live->version > *version || stopping_; });
  *version = live->version;
  return live->job;
}

JobManager::Snapshot JobManager::Update(Live& live) {
  ++live.version;
  change_cv_.notify_all();
  return Snapshot{live.job, live.version};
}

void JobManager::Persist(Live& live, const Snapshot& snapshot) {
  std::lock_guard<std::mutex> lock(live.persist_mu);
  if (snapshot.version <= live.persisted_version) return;
  // A store that cannot be written now (a database restarting): progress is written again with
  // the next update; a job's last state is tried for up to 5 s, or a restart would find it
  // RUNNING and fail it.
  const int attempts = Terminal(snapshot.job.state()) ? 10 : 1;
  absl::Status stored;
  for (int i = 0; i < attempts; ++i) {
    if (i > 0) std::this_thread::sleep_for(std::chrono::milliseconds(500));
    stored = store_->PutJob(snapshot.job);
    if (stored.ok()) {
      live.persisted_version = snapshot.version;
      return;
    }
  }
  Log(LogLevel::kWarning,
      absl::StrCat("state ", v1::Job::State_Name(snapshot.job.state()),
                   " not stored: ", stored.message()),
      snapshot.job.project_id(), snapshot.job.name());
}

void JobManager::Worker() {
  for (;;) {
    std::string name;
    {
      std::unique_lock<std::mutex> lock(mu_);
      work_cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      name = queue_.front();
      queue_.pop_front();
    }
    Run(name);
  }
}

void JobManager::Run(const std::string& name) {
  std::shared_ptr<Live> live;
  Snapshot started;
  {
    std::lock_guard<std::mutex> lock(mu_);
    const auto it = live_.find(name);
    if (it == live_.end()) return;  // cancelled while queued (Cancel ended it)
    live = it->second;
    if (live->job.state() == v1::Job::CANCELLED) {
      live_.erase(name);
      return;
    }
    live->job.set_state(v1::Job::RUNNING);
    live->job.set_stage("loading model");
    live->job.set_start_time_unix_ms(NowMs());
    started = Update(*live);
  }
  Persist(*live, started);
  const v1::Job& job = started.job;
  // The final state is written to the job store before anyone sees it (a client that saw a job
  // SUCCEEDED finds it so wherever it asks next), then published, then the job leaves live_.
  auto finish = [&](v1::Job::State state, const absl::Status& status,
                    const v1::PlanMetrics* metrics) {
    Snapshot last;
    {
      std::lock_guard<std::mutex> lock(mu_);
      last = Snapshot{live->job, live->version + 1};
    }
    v1::Job& j = last.job;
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
    Persist(*live, last);
    {
      std::lock_guard<std::mutex> lock(mu_);
      live->job = j;
      live->version = last.version;
      change_cv_.notify_all();
      live_.erase(name);  // from now on the store answers
    }
    Log(state == v1::Job::SUCCEEDED ? LogLevel::kInfo : LogLevel::kWarning,
        absl::StrFormat("job %s after %.2f s%s", v1::Job::State_Name(state),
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
    lock.unlock();
    if (new_stage) Persist(*live, snapshot);  // within a stage, watchers see it, the store not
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
  Log(LogLevel::kInfo, "job RUNNING on model " + job.model(), job.project_id(), name);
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
  // The plan before its files: a plan whose files were lost to a crash is still a plan.
  if (auto s = store_->PutPlan(name, plan->plan); !s.ok()) {
    return finish(v1::Job::FAILED, s, nullptr);
  }
  if (auto s = store_->PutPlanFiles(name, files); !s.ok()) {
    return finish(v1::Job::FAILED, s, nullptr);
  }
  finish(v1::Job::SUCCEEDED, absl::OkStatus(), &plan->plan.metrics());
}

}  // namespace covplan::server
