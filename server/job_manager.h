// JobManager: asynchronous planning jobs, queued in the job store and run by any replica that
// shares it. Workers claim queued jobs from the store (JobStore::ClaimJob: the oldest first) and
// run core BuildPlan with a cancellation token and a progress sink; a running job's state is
// kept in memory for watchers (a version counter and one condition variable) and written to the
// store at every stage and at its end, fenced by this replica's lease on it. A lease thread
// renews the leases and hears of cancels asked on other replicas. Jobs this replica does not run
// are read (and watched, by polling) from the store.
//
// Alone on its store (SQLite): jobs found QUEUED or RUNNING at start (the last process was
// killed) are marked FAILED "server restarted", and a shutdown cancels what is queued and
// running (SERVER_SHUTDOWN). Sharing the store (PostgreSQL, several replicas): a start leaves
// them to their leases (a dead replica's jobs are taken over once theirs end, and run again from
// the start), and a shutdown gives its running jobs back to the queue.
#ifndef COVPLAN_SERVER_JOB_MANAGER_H_
#define COVPLAN_SERVER_JOB_MANAGER_H_

#include <atomic>
#include <condition_variable>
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
  // Work distribution (job_store.h): this replica's id, the owner of the jobs it claims (empty:
  // <hostname>-<pid>-<random>); the lease it holds on a running job, renewed every lease_s / 4;
  // how often idle workers look for jobs that other replicas queued.
  std::string replica_id;
  double lease_s = 10;
  double poll_s = 0.5;
  // Whether other replicas share the job store (see above).
  bool shared_store = false;
};

// <hostname>-<pid>-<4 random hex digits>: a replica id that differs between processes, also
// between a process and its restart.
std::string DefaultReplicaId();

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
  // Stop taking jobs; cancel the running ones (alone) or give them back (shared); join the
  // workers.
  void Shutdown();
  const std::string& replica_id() const { return replica_id_; }
  size_t running_count();  // jobs this replica runs now

 private:
  struct Live {
    v1::Job job;
    std::atomic<bool> cancel{false};
    // Set before `cancel`: why (a v1::Job::CancelReason).
    std::atomic<int> cancel_reason{v1::Job::CANCEL_REASON_UNSPECIFIED};
    // Set with `cancel`: the replica is stopping and gives the job back (shared store); or the
    // lease was lost (another replica took the job over): the run's end is not written.
    std::atomic<bool> release{false};
    std::atomic<bool> lost{false};
    std::string lease;           // the claim's (JobStore::Claimed), set before the job is in live_
    uint64_t version = 1;        // under mu_
    int64_t stored_unix_ms = 0;  // under mu_: when progress was last written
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
  void Run(JobStore::Claimed claimed);
  void RenewLeases();
  // A change of live.job: wakes its watchers. Caller holds mu_; the result is for Persist.
  Snapshot Update(Live& live);
  // Writes the snapshot to the job store unless a newer one was written (with the plan and its
  // files, for a job's end), as long as this replica holds the job; a job's end is tried for up
  // to 5 s. FAILED_PRECONDITION (and live.lost) when the job was taken over. Caller does not
  // hold mu_.
  absl::Status Persist(Live& live, const Snapshot& snapshot, const v1::Plan* plan = nullptr,
                       const v1::PlanFiles* files = nullptr);

  JobStore* store_;
  ModelManager* models_;
  JobLimits limits_;
  std::mutex create_mu_;  // before mu_; held across a creation's job store calls
  std::mutex mu_;         // never held across a job store call
  std::string replica_id_;
  std::condition_variable work_cv_, change_cv_, lease_cv_;
  int wakeups_ = 0;  // jobs created here that no worker has looked for yet
  std::map<std::string, std::shared_ptr<Live>> live_;  // the jobs this replica runs
  bool stopping_ = false;
  bool leases_stopping_ = false;
  std::vector<std::thread> workers_;
  std::thread lease_thread_;
};

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_JOB_MANAGER_H_
