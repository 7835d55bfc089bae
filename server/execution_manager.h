// ExecutionManager: robot sessions driving a plan (paper §III-F). A session wraps a core
// ExecutionSession (core/execution/execution_session.h: the route monitor and the coverage
// bookkeeping) for one SUCCEEDED job, and maps its events to ExecutionEvents; it outlives its
// connection, so a robot that lost Wi-Fi
// reconnects with its session id and goes on: an update at or below the last sequence number
// processed is never applied twice, and a resent last update gets its answer again, so a RECORD
// lost on the way is not lost for the robot. Sessions are saved in the job store whenever they
// change what the robot must do (a waypoint reached, skipped, a replan, obstacles) and at most
// once a second otherwise, so a restarted server resumes a session where it left it; a
// pose-only update lost with a crash is superseded by the robot's next pose.
//
// Memory: a session leaves memory when it is DONE and when no update came for
// `idle_eviction_s`; it is saved first, and an update or reconnect with its id resumes it from
// the job store. The plan, its bundle and what each viewpoint sees are computed once per job and
// shared by the job's sessions (the load bench's 20 robots restarting missions grew the server
// by 100 MB a minute and opened each session in 300 ms before).
#ifndef COVPLAN_SERVER_EXECUTION_MANAGER_H_
#define COVPLAN_SERVER_EXECUTION_MANAGER_H_

#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "core/execution/execution_session.h"
#include "core/execution/plan_visibility.h"
#include "covplan/v1/service.pb.h"
#include "server/job_store.h"
#include "server/model_manager.h"

namespace covplan::server {

// A robot session's robot name: logged and stored, so bounded.
inline constexpr size_t kMaxRobotNameBytes = 128;
// Obstacle points one RobotUpdate may carry (a lidar scan's worth, downsampled).
inline constexpr int kMaxObstaclePointsPerUpdate = 20000;

// Robot sessions a server holds in memory (those only in the job store do not count): a new
// session beyond either is RESOURCE_EXHAUSTED. Resuming a saved session counts as opening one.
struct SessionLimits {
  size_t max_sessions = 20000;
  size_t max_sessions_per_project = 5000;
  double obstacle_ttl_s = 600;  // MonitorOptions::obstacle_ttl_s
  // Other replicas share the job store, and a robot that reconnects may reach any of them: an
  // update whose sequence skips some, while the stored session is newer than this replica's
  // copy (they went to another replica), resumes the session from the store.
  bool shared_store = false;
};

class ExecutionManager {
 public:
  ExecutionManager(JobStore* store, ModelManager* models, double idle_eviction_s = 600,
                   SessionLimits limits = {})
      : store_(store),
        models_(models),
        idle_eviction_ms_(idle_eviction_s * 1000),
        limits_(limits) {}

  // Opens a session for a job (FailedPrecondition unless it SUCCEEDED) or finds one by id.
  absl::StatusOr<std::string> Open(const v1::RobotUpdate& first);
  // Applies one update and returns the events to send.
  absl::StatusOr<std::vector<v1::ExecutionEvent>> Handle(const std::string& session,
                                                         const v1::RobotUpdate& update);
  // Sessions in memory (not those only in the job store).
  size_t session_count();

  // A job's sessions in memory as the viewer shows them (server/viewer_http.h): robot, last
  // position (plan frame) and progress. A session busy with an update is read after it.
  struct LiveSession {
    std::string id, robot;
    std::optional<Eigen::Vector3f> position;
    bool done = false;
    SessionProgress progress;
    int64_t active_unix_ms = 0;
  };
  std::vector<LiveSession> LiveSessions(const std::string& job);

 private:
  struct Session;
  struct JobView;
  // The shared, read-only part of a job's sessions (computed on first use, once however many
  // sessions open at the same time; kept while a session uses it and for the last few jobs).
  absl::StatusOr<std::shared_ptr<const JobView>> View(const std::string& job);
  // Reads the job's plan and bundle and computes what each viewpoint sees (no cache).
  absl::StatusOr<std::shared_ptr<const JobView>> ComputeView(const std::string& job);
  // A session for a SUCCEEDED plan job, with its monitor and per-viewpoint visibility.
  absl::StatusOr<std::shared_ptr<Session>> Build(const std::string& job);
  // A session saved by this or an earlier server process.
  absl::StatusOr<std::shared_ptr<Session>> Resume(const std::string& id);
  // The session in memory, or resumed from the job store.
  absl::StatusOr<std::shared_ptr<Session>> Find(const std::string& id);
  // Saves `s` with `answer` as its last answer (null: the one it has).
  absl::Status Save(Session& s, const std::vector<v1::ExecutionEvent>* answer);
  // Saves and drops the sessions no update reached for idle_eviction_ms_. The saves run
  // without mu_, so other streams' lookups do not wait on the job store.
  void EvictIdle();
  // Drops `s` from memory; its mu must be held and it must have been saved since its last
  // update. An update that found `s` before sees `evicted` and resumes it from the job store.
  void Drop(Session& s);

  struct JobView {
    std::shared_ptr<const ModelBundle> bundle;
    v1::Plan plan;
    // Targets each viewpoint of the plan sees (recomputed from its sensor pose), and how many
    // viewpoints cover each target; kept after the bundle, which it points into.
    std::shared_ptr<const PlanVisibility> visibility;
    std::shared_ptr<const NavLayers> layers;  // the bundle's (ExecutionLayers)
  };
  // Maps a core event to the stream's.
  static v1::ExecutionEvent ToProto(const SessionEvent& e);
  struct Session {
    std::mutex mu;
    std::string id, job, robot;
    int64_t saved_unix_ms = 0, active_unix_ms = 0;
    bool done = false;
    std::vector<std::string> last_answer;
    std::shared_ptr<const JobView> view;
    std::unique_ptr<ExecutionSession> run;
    uint64_t last_sequence = 0;
    bool announced = false;  // its SESSION event was sent
    bool evicted = false;    // out of sessions_: an update must look the session up again
  };
  JobStore* store_;
  ModelManager* models_;
  const double idle_eviction_ms_;
  const SessionLimits limits_;
  // RESOURCE_EXHAUSTED when one more session of `project` would pass a limit; needs mu_.
  absl::Status CheckRoomLocked(const std::string& project) const;
  // Lock order: a session's mu, then mu_; under mu_ a session's mu is only try-locked.
  std::mutex mu_;
  std::map<std::string, std::shared_ptr<Session>> sessions_;
  std::mutex views_mu_;
  std::condition_variable views_computed_;
  std::set<std::string> computing_;  // jobs whose view a session is computing
  std::map<std::string, std::weak_ptr<const JobView>> views_;
  std::vector<std::shared_ptr<const JobView>> recent_views_;  // the last few, kept alive
};

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_EXECUTION_MANAGER_H_
