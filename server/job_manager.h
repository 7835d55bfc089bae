// JobManager: asynchronous planning jobs. A bounded queue (RESOURCE_EXHAUSTED when full), a
// pool of worker threads running core BuildPlan with a cancellation token and a progress sink,
// the job's state kept in memory for watchers (a version counter and one condition variable)
// and written to the JobStore at every state change. Jobs found QUEUED or RUNNING when the
// server starts (it was killed) are marked FAILED "server restarted"; they are not re-queued,
// since their client may no longer want them.
#ifndef COVPLAN_SERVER_JOB_MANAGER_H_
#define COVPLAN_SERVER_JOB_MANAGER_H_

#include <atomic>
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "core/plan/plan_options.h"
#include "server/job_store.h"
#include "server/model_manager.h"

namespace covplan::server {

// CreatePlanJobRequest.request_id / CreateSweepRequest.request_id: stored, so bounded.
inline constexpr size_t kMaxRequestIdBytes = 128;

struct JobLimits {
  int workers = 2;
  size_t queue_capacity = 64;        // jobs waiting, all projects
  size_t max_jobs_per_project = 16;  // queued + running, per project
  // Candidates x the target points within the sensor's range of one (EstimatePlan: the reward
  // stage's work): the Willow Garage office at the default spacing is ~4e8, the 10-storey
  // 15,000 m2 building ~1.5e10. 0: no limit.
  double max_candidate_target_pairs = kDefaultMaxCandidateTargetPairs;
};

class JobManager {
 public:
  // Create checks a request completely before it is queued: its options against the model
  // (InvalidArgument: bad numbers, a start off every floor, a sensor path), its cost and the
  // project's quota (ResourceExhausted), so a job that is accepted can run.
  JobManager(JobStore* store, ModelManager* models, JobLimits limits);
  ~JobManager();

  absl::StatusOr<v1::Job> Create(const v1::CreatePlanJobRequest& request);
  absl::StatusOr<v1::Job> CreateSweep(const v1::CreateSweepRequest& request);
  absl::StatusOr<v1::Job> Get(const std::string& name);
  absl::StatusOr<v1::Job> Cancel(const std::string& name);
  // Removes a finished job with its plan and files; FAILED_PRECONDITION (JOB_NOT_FINISHED) while
  // it is queued or running.
  absl::Status Delete(const std::string& name);
  // Waits up to `timeout` for the job to change past `*version`; returns its state and
  // updates *version. NotFound for an unknown job.
  absl::StatusOr<v1::Job> WaitForChange(const std::string& name, uint64_t* version,
                                        std::chrono::milliseconds timeout);
  // Stop taking jobs, cancel the running ones, and join the workers.
  void Shutdown();

 private:
  struct Live {
    v1::Job job;
    std::atomic<bool> cancel{false};
    // Set before `cancel`: why (a v1::Job::CancelReason).
    std::atomic<int> cancel_reason{v1::Job::CANCEL_REASON_UNSPECIFIED};
    uint64_t version = 1;  // under mu_
    // The job store's copy: written without mu_ (a slow disk stalls only this job's writer),
    // newest version last.
    std::mutex persist_mu;
    uint64_t persisted_version = 0;  // under persist_mu
  };
  struct Snapshot {
    v1::Job job;
    uint64_t version = 0;
  };
  absl::StatusOr<v1::Job> Create(const v1::CreatePlanJobRequest& request,
                                 const v1::SweepAxes* sweep);
  absl::Status CheckRequest(const std::string& model, const v1::PlanOptions& options,
                            const v1::SweepAxes* sweep);
  // The answer to a request whose request_id `existing` has: that job when the request is the
  // same, ALREADY_EXISTS (reason REQUEST_ID_REUSED) when it is another.
  absl::StatusOr<v1::Job> Retried(const v1::Job& existing, const v1::CreatePlanJobRequest& r,
                                  const v1::SweepAxes* sweep);
  void Worker();
  void Run(const std::string& name);
  // A change of live.job: wakes its watchers. Caller holds mu_; the result is for Persist.
  Snapshot Update(Live& live);
  // Writes the snapshot to the job store unless a newer one was written. Caller does not hold
  // mu_.
  void Persist(Live& live, const Snapshot& snapshot);

  JobStore* store_;
  ModelManager* models_;
  JobLimits limits_;
  std::mutex create_mu_;  // before mu_; held across a creation's job store calls
  std::mutex mu_;         // never held across a job store call
  std::condition_variable work_cv_, change_cv_;
  std::deque<std::string> queue_;
  std::map<std::string, std::shared_ptr<Live>> live_;  // watchers hold copies
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_JOB_MANAGER_H_
