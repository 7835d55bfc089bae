#include "server/viewer_http.h"

#include <map>
#include <nlohmann/json.hpp>

#include "core/plan/plan_export.h"
#include "core/util/file_io.h"
#include "server/auth.h"
#include "server/execution_manager.h"
#include "server/job_store.h"
#include "server/log.h"

// Last: cpp-httplib includes <resolv.h>, whose _res macro breaks Eigen's templates after it.
#include <httplib.h>  // NOLINT(build/include_order)

namespace covplan::server {
namespace {

// What /viewer/assets/ serves: the page's script and the three.js modules it imports (three's
// build and the addons GLTFLoader and OrbitControls with what they import). Nothing else of the
// folder is reachable, whatever the path says.
const std::map<std::string, std::string>& Assets() {
  static const auto* assets = new std::map<std::string, std::string>{
      {"viewer.js", "text/javascript"},
      {"three/build/three.module.js", "text/javascript"},
      {"three/build/three.core.js", "text/javascript"},
      {"three/examples/jsm/loaders/GLTFLoader.js", "text/javascript"},
      {"three/examples/jsm/utils/BufferGeometryUtils.js", "text/javascript"},
      {"three/examples/jsm/utils/SkeletonUtils.js", "text/javascript"},
      {"three/examples/jsm/controls/OrbitControls.js", "text/javascript"},
  };
  return *assets;
}

// One object per answer, an entry per line. Names as given (a robot's may be any bytes):
// invalid UTF-8 is replaced, not thrown.
std::string Dump(const nlohmann::json& j) {
  return j.dump(1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

void Error(httplib::Response& res, int code, const std::string& message) {
  res.status = code;
  res.set_header("Cache-Control", "no-store");
  res.set_content(Dump({{"error", message}}), "application/json");
}

// The job of an /api/ request after the token check, or false with the response written.
bool AuthorizedJob(const ViewerContext& c, const httplib::Request& req, httplib::Response& res,
                   v1::Job& job) {
  const std::string project = req.matches[1];
  const std::string name = "projects/" + project + "/jobs/" + std::string(req.matches[2]);
  const std::string header = req.get_header_value("Authorization");
  const std::string peer = "http:" + req.remote_addr + ":" + std::to_string(req.remote_port);
  const grpc::Status denied = c.auth->CheckAuthorization(
      req.has_header("Authorization") ? &header : nullptr, project, peer);
  if (!denied.ok()) {
    const bool other_project = denied.error_code() == grpc::StatusCode::PERMISSION_DENIED;
    if (!other_project) res.set_header("WWW-Authenticate", "Bearer");
    Error(res, other_project ? 403 : 401, denied.error_message());
    return false;
  }
  auto found = c.store->GetJob(name);
  if (!found.ok()) {
    const bool missing = found.status().code() == absl::StatusCode::kNotFound;
    Error(res, missing ? 404 : 500,
          missing ? "no job " + name : std::string(found.status().message()));
    return false;
  }
  job = *std::move(found);
  return true;
}

// A SUCCEEDED plan job's, or false with 409 written.
bool HasPlan(const v1::Job& job, httplib::Response& res) {
  if (job.has_sweep_axes()) {
    Error(res, 409, "job " + job.name() + " is a sweep: it has a table, not a plan");
    return false;
  }
  if (job.state() != v1::Job::SUCCEEDED) {
    Error(res, 409,
          "job " + job.name() + " is " + v1::Job::State_Name(job.state()) +
              (job.error().empty() ? "" : ": " + job.error()) + "; a plan exists once SUCCEEDED");
    return false;
  }
  return true;
}

std::string SessionsJson(const std::vector<ExecutionManager::LiveSession>& sessions) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& s : sessions) {
    list.push_back(
        {{"id", s.id},
         {"robot", s.robot},
         {"position",
          s.position ? nlohmann::json::array({s.position->x(), s.position->y(), s.position->z()})
                     : nlohmann::json(nullptr)},
         {"done", s.done},
         {"waypoints_done", s.progress.waypoints_done},
         {"waypoints_total", s.progress.waypoints_total},
         {"next_waypoint", s.progress.next_waypoint},
         {"distance_left_m", s.progress.distance_left_m},
         {"coverage_recorded", s.progress.coverage_recorded},
         {"active_unix_ms", s.active_unix_ms}});
  }
  return Dump({{"sessions", list}});
}

}  // namespace

std::string ViewerDir() { return SharePath("COVPLAN_VIEWER_DIR", "viewer"); }

void AddViewerRoutes(httplib::Server& http, const ViewerContext& c) {
  constexpr char kJob[] = R"(/projects/([A-Za-z0-9_-]{1,63})/jobs/([A-Za-z0-9_.-]{1,128}))";
  http.Get(std::string("/viewer") + kJob, [c](const httplib::Request&, httplib::Response& res) {
    auto page = ReadFile(c.viewer_dir + "/index.html");
    if (!page.ok()) {
      Log(LogLevel::kError, "the viewer page is missing: " + std::string(page.status().message()));
      return Error(res, 500, "this server has no viewer files (its log says where it looked)");
    }
    res.set_header("Cache-Control", "no-cache");
    res.set_content(*page, "text/html; charset=utf-8");
  });
  http.Get(R"(/viewer/assets/(.+))", [c](const httplib::Request& req, httplib::Response& res) {
    const auto it = Assets().find(req.matches[1]);
    if (it == Assets().end()) return Error(res, 404, "no such viewer asset");
    auto bytes = ReadFile(c.viewer_dir + "/" + it->first);
    if (!bytes.ok()) {
      Log(LogLevel::kError, "a viewer asset is missing: " + std::string(bytes.status().message()));
      return Error(res, 500, "this server lacks the viewer asset " + it->first);
    }
    res.set_header("Cache-Control", "max-age=3600");
    res.set_content(*bytes, it->second);
  });
  http.Get(std::string("/api/v1") + kJob + "/plan.json",
           [c](const httplib::Request& req, httplib::Response& res) {
             v1::Job job;
             if (!AuthorizedJob(c, req, res, job) || !HasPlan(job, res)) return;
             auto plan = c.store->GetPlan(job.name());
             if (!plan.ok()) return Error(res, 500, std::string(plan.status().message()));
             res.set_header("Cache-Control", "no-store");
             res.set_content(PlanToJson(*plan), "application/json");
           });
  http.Get(std::string("/api/v1") + kJob + "/plan.glb",
           [c](const httplib::Request& req, httplib::Response& res) {
             v1::Job job;
             if (!AuthorizedJob(c, req, res, job) || !HasPlan(job, res)) return;
             auto files = c.store->GetPlanFiles(job.name());
             if (!files.ok()) {
               const bool missing = files.status().code() == absl::StatusCode::kNotFound;
               return Error(res, missing ? 404 : 500, std::string(files.status().message()));
             }
             for (const auto& f : files->files()) {
               if (f.name() != "plan.glb") continue;
               res.set_header("Cache-Control", "no-store");
               res.set_content(f.data(), "model/gltf-binary");
               return;
             }
             Error(res, 404,
                   "job " + job.name() +
                       " has no plan.glb (planned by a covplan before 3D "
                       "scenes; plan it again)");
           });
  http.Get(std::string("/api/v1") + kJob + "/sessions", [c](const httplib::Request& req,
                                                            httplib::Response& res) {
    v1::Job job;
    if (!AuthorizedJob(c, req, res, job)) return;
    res.set_header("Cache-Control", "no-store");
    res.set_content(SessionsJson(c.sessions->LiveSessions(job.name())), "application/json");
  });
}

}  // namespace covplan::server
