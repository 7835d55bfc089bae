// The browser viewer, on the server's HTTP port (--metrics-listen) beside /metrics, with
// --viewer:
//
//   GET /viewer/projects/{p}/jobs/{j}   the page (server/viewer/index.html): the job's plan.glb
//                                       in three.js, a storey filter, the stops with what each
//                                       covers, and the robots driving the plan, live
//   GET /viewer/assets/{file}           the page's script and three.js (npm, pinned by
//                                       package-lock.json), served from the viewer folder, no CDN
//   GET /api/v1/projects/{p}/jobs/{j}/plan.json   the Plan (protobuf JSON, as GetPlan)
//   GET /api/v1/projects/{p}/jobs/{j}/plan.glb    the job's plan.glb (plan_scene.h)
//   GET /api/v1/projects/{p}/jobs/{j}/sessions    the job's execution sessions in memory:
//       {"sessions": [{id, robot, position: [x, y, z] | null, done, waypoints_done,
//         waypoints_total, next_waypoint, distance_left_m, coverage_recorded, active_unix_ms}]}
//
// The page and its assets hold no project data and need no token. The /api/ routes follow the
// gRPC API's rules (auth.h): `Authorization: Bearer <token>` for the job's project; no or a bad
// token is 401, another project's 403, a job that does not exist 404, a job without a plan yet
// 409; errors are {"error": "..."}. The page takes the token from its URL's fragment
// (#token=...), which browsers never send to the server, and sends it as that header.
//
// Thread safety: handlers run on cpp-httplib's worker threads; everything they touch (JobStore,
// ExecutionManager, Authorizer) is thread-safe.
#ifndef COVPLAN_SERVER_VIEWER_HTTP_H_
#define COVPLAN_SERVER_VIEWER_HTTP_H_

#include <string>

namespace httplib {
class Server;
}

namespace covplan::server {

class Authorizer;
class ExecutionManager;
class JobStore;

struct ViewerContext {
  JobStore* store = nullptr;
  ExecutionManager* sessions = nullptr;
  const Authorizer* auth = nullptr;
  std::string viewer_dir;  // index.html, viewer.js and three/ (ViewerDir())
};

// $COVPLAN_VIEWER_DIR, else <executable>/../share/covplan/viewer (the build tree and an
// installed covplan both lay it out there).
std::string ViewerDir();

void AddViewerRoutes(httplib::Server& http, const ViewerContext& context);

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_VIEWER_HTTP_H_
