// The browser viewer against the real server (server/viewer_http.h): its /api/ routes follow
// the token rules of the gRPC API and serve the plan, its plan.glb and the live sessions; the
// page, opened in Debian's Chromium (headless, software WebGL, driven by Playwright), loads the
// scene with one marker per stop of the plan and shows the robot driving it. A screenshot is
// kept in <build>/artifacts/viewer_artificial.png.
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "client/remote/remote_client.h"
#include "client/robot/robot_session.h"
#include "tests/support/server_process.h"
#include "tests/support/test_meshes.h"

// Last: cpp-httplib includes <resolv.h>, whose _res macro breaks Eigen's templates after it.
#include <httplib.h>  // NOLINT(build/include_order)

namespace covplan {
namespace {

namespace fs = std::filesystem;

std::string Shell(const std::string& command) { return testing_util::RunCommand(command).line(); }

// A server with tokens, and a plan job of project "alpha" on the artificial building.
class ViewerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // CTest runs each test in a process of its own, two at a time: a folder per process.
    const std::string dir = testing_util::FreshDir("viewer_" + std::to_string(getpid()));
    data_ = new std::string(dir + "/data");
    fs::create_directories(*data_);
    alpha_ = new std::string(TokenAdmin(*data_, "create --project alpha"));
    beta_ = new std::string(TokenAdmin(*data_, "create --project beta"));
    server_ = new Server(*data_, {"--require-auth", "--metrics-listen", "127.0.0.1:0", "--viewer"});
    remote::RemoteClient client(server_->address(), 60, *alpha_);
    auto model = client.Upload("alpha", testing_util::DataPath("artificial_building.obj"));
    ASSERT_TRUE(model.ok()) << model.status();
    ASSERT_EQ(client.WaitForModel(model->name(), 120)->state(), v1::Model::READY);
    v1::PlanOptions o;
    o.mutable_start()->set_x(1.5);
    o.mutable_start()->set_y(1.5);
    o.set_selector("greedy");  // the viewer, not the selection, is under test
    auto job = client.CreatePlanJob(model->name(), o);
    ASSERT_TRUE(job.ok()) << job.status();
    ASSERT_EQ(client.Watch(job->name(), nullptr, 120)->state(), v1::Job::SUCCEEDED);
    job_ = new std::string(job->name());
    auto plan = client.GetPlan(*job_);
    ASSERT_TRUE(plan.ok()) << plan.status();
    plan_ = new v1::Plan(*plan);
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }

  static httplib::Client Http() {
    httplib::Client http("127.0.0.1", server_->metrics_port());
    http.set_read_timeout(30, 0);
    return http;
  }
  // A robot of project alpha that opened a session on the job and reported one position.
  static std::unique_ptr<robot::RobotSession> Drive(const std::string& name,
                                                    const v1::Vec3& position) {
    remote::ConnectionOptions as_alpha;
    as_alpha.token = *alpha_;
    auto session = std::make_unique<robot::RobotSession>(server_->address(), *job_, as_alpha);
    v1::RobotUpdate u;
    u.set_robot(name);
    *u.mutable_position() = position;
    EXPECT_TRUE(session->Send(u).ok());
    return session;
  }
  static httplib::Headers Bearer(const std::string& token) {
    return {{"Authorization", "Bearer " + token}};
  }

  static inline std::string* data_ = nullptr;
  static inline std::string* alpha_ = nullptr;
  static inline std::string* beta_ = nullptr;
  static inline std::string* job_ = nullptr;
  static inline v1::Plan* plan_ = nullptr;
  static inline Server* server_ = nullptr;
};

TEST_F(ViewerTest, ApiFollowsTheTokenRulesAndServesThePlanItsSceneAndLiveSessions) {
  ASSERT_NE(server_->metrics_port(), 0);
  auto http = Http();
  const std::string api = "/api/v1/" + *job_;
  // No token, a bad one: 401 with a Bearer challenge; another project's: 403. JSON errors.
  auto none = http.Get(api + "/plan.json");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->status, 401);
  EXPECT_EQ(none->get_header_value("WWW-Authenticate"), "Bearer");
  EXPECT_NE(none->body.find("\"error\""), std::string::npos) << none->body;
  EXPECT_EQ(http.Get(api + "/plan.glb", Bearer("cvp_nope"))->status, 401);
  auto other = http.Get(api + "/plan.glb", Bearer(*beta_));
  EXPECT_EQ(other->status, 403);
  EXPECT_NE(other->body.find("not for project 'alpha'"), std::string::npos) << other->body;
  EXPECT_EQ(http.Get("/api/v1/projects/alpha/jobs/jnothere/plan.json", Bearer(*alpha_))->status,
            404);

  // The plan as GetPlan has it, and the scene.
  auto json = http.Get(api + "/plan.json", Bearer(*alpha_));
  ASSERT_EQ(json->status, 200) << json->body;
  v1::Plan read;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json->body, &read).ok());
  EXPECT_EQ(read.viewpoints_size(), plan_->viewpoints_size());
  auto glb = http.Get(api + "/plan.glb", Bearer(*alpha_));
  ASSERT_EQ(glb->status, 200);
  EXPECT_EQ(glb->get_header_value("Content-Type"), "model/gltf-binary");
  EXPECT_EQ(glb->body.substr(0, 4), "glTF");
  // Valid glTF 2.0 by the Khronos validator: no errors, no warnings.
  const std::string glb_file = testing_util::WriteInFreshDir(
      "viewer_glb_" + std::to_string(getpid()), "plan.glb", glb->body);
  const std::string report = Shell("node " + std::string(COVPLAN_VALIDATE_GLB_JS) + " " + glb_file);
  const auto issues = nlohmann::json::parse(report, nullptr, /*allow_exceptions=*/false);
  ASSERT_FALSE(issues.is_discarded()) << report;
  EXPECT_EQ(issues.value("numErrors", -1), 0) << report;
  EXPECT_EQ(issues.value("numWarnings", -1), 0) << report;

  // The page and the allowed assets need no token; nothing else of the folder is served.
  auto page = http.Get("/viewer/" + *job_);
  ASSERT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("viewer.js"), std::string::npos);
  EXPECT_EQ(http.Get("/viewer/assets/three/build/three.module.js")->status, 200);
  EXPECT_EQ(http.Get("/viewer/assets/three/package.json")->status, 404);
  EXPECT_EQ(http.Get("/viewer/assets/../index.html")->status, 404);

  // A robot driving the plan shows up with its position and progress.
  auto sessions = http.Get(api + "/sessions", Bearer(*alpha_));
  ASSERT_EQ(sessions->status, 200);
  EXPECT_EQ(sessions->body.find("\"id\""), std::string::npos) << sessions->body;
  const auto robot = Drive("spot-7", plan_->start());
  sessions = http.Get(api + "/sessions", Bearer(*alpha_));
  ASSERT_EQ(sessions->status, 200);
  EXPECT_NE(sessions->body.find("\"robot\": \"spot-7\""), std::string::npos) << sessions->body;
  EXPECT_NE(sessions->body.find("\"waypoints_total\": " + std::to_string(plan_->viewpoints_size())),
            std::string::npos)
      << sessions->body;
  EXPECT_EQ(sessions->body.find("\"position\": null"), std::string::npos) << sessions->body;
  EXPECT_EQ(http.Get(api + "/sessions", Bearer(*beta_))->status, 403);
}

// Without --viewer the HTTP port serves metrics only: no page, no plan API.
TEST(Viewer, OffUnlessAskedFor) {
  Server server(testing_util::FreshDir("viewer_off_" + std::to_string(getpid())),
                {"--metrics-listen", "127.0.0.1:0"});
  httplib::Client http("127.0.0.1", server.metrics_port());
  EXPECT_EQ(http.Get("/metrics")->status, 200);
  EXPECT_EQ(http.Get("/viewer/projects/a/jobs/j1")->status, 404);
  EXPECT_EQ(http.Get("/viewer/assets/viewer.js")->status, 404);
  EXPECT_EQ(http.Get("/api/v1/projects/a/jobs/j1/plan.json")->status, 404);
}

// What the page shows in Debian's Chromium, driven by Playwright (viewer_check.js): it waits for
// the page to leave "loading" (and for a robot, when asked) instead of guessing a time.
nlohmann::json Shown(const std::string& url, const std::string& screenshot = "",
                     bool wait_robots = false) {
  const std::string out = Shell(
      "node " + std::string(COVPLAN_VIEWER_CHECK_JS) + " " + COVPLAN_CHROMIUM + " '" + url + "'" +
      (screenshot.empty() ? "" : " " + screenshot) + (wait_robots ? " --wait-robots" : ""));
  auto shown = nlohmann::json::parse(out, nullptr, /*allow_exceptions=*/false);
  EXPECT_FALSE(shown.is_discarded()) << "viewer_check.js printed: " << out;
  return shown.is_discarded() ? nlohmann::json::object() : shown;
}

TEST_F(ViewerTest, PageShowsEveryStopAndTheRobotInChromium) {
  ASSERT_TRUE(fs::exists(COVPLAN_CHROMIUM))
      << COVPLAN_CHROMIUM << " is missing: scripts/install-deps.sh installs Debian's chromium";
  const auto robot = Drive("spot-9", plan_->viewpoints(0).base_position());

  const std::string url = "http://127.0.0.1:" + std::to_string(server_->metrics_port()) +
                          "/viewer/" + *job_ + "#token=" + *alpha_;
  // The screenshot, kept for people to look at: a rendered scene is far from a blank page.
  fs::create_directories(COVPLAN_ARTIFACT_DIR);
  const std::string shot = std::string(COVPLAN_ARTIFACT_DIR) + "/viewer_artificial.png";
  fs::remove(shot);
  const nlohmann::json shown = Shown(url, shot, /*wait_robots=*/true);
  EXPECT_EQ(shown.value("state", ""), "ready") << shown.dump();
  EXPECT_EQ(shown.value("stopCount", -1), plan_->viewpoints_size()) << shown.dump();
  EXPECT_EQ(shown.value("rows", -1), plan_->viewpoints_size()) << "a list row per stop";
  EXPECT_EQ(shown.value("storeyCount", -1), 1);
  EXPECT_GE(shown.value("robotCount", 0), 1);  // spot-9, and spot-7 when the tests share a server
  EXPECT_NE(shown.value("robotsText", "").find("spot-9"), std::string::npos) << shown.dump();
  ASSERT_TRUE(fs::exists(shot));
  EXPECT_GT(fs::file_size(shot), 40000u) << shot;

  // Without the token the page says why it shows nothing.
  const nlohmann::json refused = Shown(url.substr(0, url.find('#')));
  EXPECT_EQ(refused.value("state", ""), "error") << refused.dump();
  EXPECT_NE(refused.value("status", "").find("#token="), std::string::npos) << refused.dump();
}

}  // namespace
}  // namespace covplan
