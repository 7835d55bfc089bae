// ExecutionManager: robot sessions driving a plan (paper §III-F). A session wraps a core
// RouteMonitor for one SUCCEEDED job; it outlives its connection, so a robot that lost Wi-Fi
// reconnects with its session id and goes on (updates at or below the last sequence number
// processed are ignored, so a resent update is never applied twice). Sessions live in memory.
#ifndef COVPLAN_SERVER_EXECUTION_MANAGER_H_
#define COVPLAN_SERVER_EXECUTION_MANAGER_H_

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/execution/route_monitor.h"
#include "covplan/v1/service.pb.h"
#include "server/job_store.h"
#include "server/model_manager.h"

namespace covplan::server {

class ExecutionManager {
 public:
  ExecutionManager(JobStore* store, ModelManager* models) : store_(store), models_(models) {}

  // Opens a session for a job (FailedPrecondition unless it SUCCEEDED) or finds one by id.
  absl::StatusOr<std::string> Open(const v1::RobotUpdate& first);
  // Applies one update and returns the events to send.
  absl::StatusOr<std::vector<v1::ExecutionEvent>> Handle(const std::string& session,
                                                         const v1::RobotUpdate& update);

 private:
  struct Session {
    std::mutex mu;
    std::string id, job;
    std::shared_ptr<const ModelBundle> bundle;
    v1::Plan plan;
    std::unique_ptr<RouteMonitor> monitor;
    uint64_t last_sequence = 0;
    Eigen::Vector3f pose = Eigen::Vector3f::Zero();
    bool have_pose = false;
    // Targets each viewpoint of the plan sees (recomputed from its sensor pose at Open), and
    // how many viewpoints still to come or recorded cover each target.
    std::vector<std::vector<uint32_t>> visible;
    std::vector<uint32_t> cover_count;
    std::vector<char> recorded_target;
    size_t plan_covered = 0, recorded = 0;
    bool announced = false;
  };
  JobStore* store_;
  ModelManager* models_;
  std::mutex mu_;
  std::map<std::string, std::shared_ptr<Session>> sessions_;
};

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_EXECUTION_MANAGER_H_
