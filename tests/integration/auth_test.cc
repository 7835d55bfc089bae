// Access control against the real server: tokens issued by the admin command, checked on every
// RPC; other projects' resources are PERMISSION_DENIED for reads, writes, watches and
// execution sessions; missing, malformed, unknown and revoked tokens UNAUTHENTICATED; health
// needs no token; neither the store nor the log holds a token's secret.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "client/remote/remote_client.h"
#include "client/robot/robot_session.h"
#include "covplan/v1/service.pb.h"
#include "tests/support/server_process.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

namespace fs = std::filesystem;
using remote::RemoteClient;

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

v1::PlanOptions Options() {
  v1::PlanOptions o;
  o.mutable_start()->set_x(1.5);
  o.mutable_start()->set_y(1.5);
  o.set_selector("greedy");  // the service, not the selection, is under test
  return o;
}

TEST(Auth, TokensArePerProjectAndNeverStoredOrLogged) {
  const std::string dir = testing_util::FreshDir("auth");
  const std::string data = dir + "/data";
  fs::create_directories(data);
  const std::string alpha = TokenAdmin(data, "create --project alpha --label backend");
  const std::string beta = TokenAdmin(data, "create --project beta");
  ASSERT_EQ(alpha.rfind("cvp_", 0), 0u) << alpha;
  ASSERT_EQ(beta.rfind("cvp_", 0), 0u) << beta;
  const std::string log = dir + "/server.log";
  Server server(data, {"--require-auth"}, log);
  const std::string model_file = testing_util::DataPath("artificial_building.obj");

  RemoteClient as_beta(server.address(), 60, beta);
  auto beta_model = as_beta.Upload("beta", model_file);
  ASSERT_TRUE(beta_model.ok()) << beta_model.status();
  ASSERT_EQ(as_beta.WaitForModel(beta_model->name(), 120)->state(), v1::Model::READY);
  auto beta_job = as_beta.CreatePlanJob(beta_model->name(), Options());
  ASSERT_TRUE(beta_job.ok()) << beta_job.status();
  ASSERT_EQ(as_beta.Watch(beta_job->name(), nullptr, 120)->state(), v1::Job::SUCCEEDED);

  using C = absl::StatusCode;
  // No token, a malformed one, a well-formed unknown one: UNAUTHENTICATED. Health is open.
  RemoteClient anonymous(server.address(), 10, "");
  EXPECT_EQ(anonymous.ListModels("beta").status().code(), C::kUnauthenticated);
  EXPECT_TRUE(*anonymous.Serving());
  EXPECT_EQ(RemoteClient(server.address(), 10, "hello").ListModels("beta").status().code(),
            C::kUnauthenticated);
  const std::string forged = "cvp_0123456789abcdef_" + std::string(64, 'a');
  EXPECT_EQ(RemoteClient(server.address(), 10, forged).GetJob(beta_job->name()).status().code(),
            C::kUnauthenticated);
  // The right format with beta's id and another secret: UNAUTHENTICATED too.
  const std::string wrong_secret = beta.substr(0, 21) + std::string(64, 'b');
  EXPECT_EQ(RemoteClient(server.address(), 10, wrong_secret).ListModels("beta").status().code(),
            C::kUnauthenticated);

  // alpha's token on beta's resources: PERMISSION_DENIED, reads, writes and watches alike.
  RemoteClient as_alpha(server.address(), 10, alpha);
  EXPECT_TRUE(as_alpha.ListModels("alpha").ok());
  EXPECT_EQ(as_alpha.ListModels("beta").status().code(), C::kPermissionDenied);
  EXPECT_EQ(as_alpha.GetModel(beta_model->name()).status().code(), C::kPermissionDenied);
  EXPECT_EQ(as_alpha.DeleteModel(beta_model->name()).code(), C::kPermissionDenied);
  EXPECT_EQ(as_alpha.Upload("beta", model_file).status().code(), C::kPermissionDenied);
  EXPECT_EQ(as_alpha.CreatePlanJob(beta_model->name(), Options()).status().code(),
            C::kPermissionDenied);
  EXPECT_EQ(as_alpha.GetJob(beta_job->name()).status().code(), C::kPermissionDenied);
  EXPECT_EQ(as_alpha.ListJobs("beta").status().code(), C::kPermissionDenied);
  EXPECT_EQ(as_alpha.CancelJob(beta_job->name()).status().code(), C::kPermissionDenied);
  EXPECT_EQ(as_alpha.Watch(beta_job->name(), nullptr, 10).status().code(), C::kPermissionDenied);
  EXPECT_EQ(as_alpha.GetPlan(beta_job->name()).status().code(), C::kPermissionDenied);
  EXPECT_EQ(as_alpha.GetPlanFiles(beta_job->name()).status().code(), C::kPermissionDenied);
  // ...also for a resource that does not exist: nothing tells whether beta has it.
  EXPECT_EQ(as_alpha.GetJob("projects/beta/jobs/none").status().code(), C::kPermissionDenied);
  robot::RobotSession intruder(server.address(), beta_job->name(), 0, alpha);
  EXPECT_EQ(intruder.Send(v1::RobotUpdate()).status().code(), C::kPermissionDenied);
  robot::RobotSession robot(server.address(), beta_job->name(), 0, beta);
  EXPECT_TRUE(robot.Send(v1::RobotUpdate()).ok()) << "beta's own robot may drive beta's plan";

  // Revoked: UNAUTHENTICATED from then on.
  const std::string id = alpha.substr(4, 16);
  EXPECT_NE(TokenAdmin(data, "list").find(id), std::string::npos);
  EXPECT_EQ(TokenAdmin(data, "revoke " + id), "revoked " + id);
  EXPECT_NE(TokenAdmin(data, "list --project alpha").find("REVOKED"), std::string::npos);
  EXPECT_EQ(as_alpha.ListModels("alpha").status().code(), C::kUnauthenticated);
  server.Stop(SIGTERM);

  // Only hashes are stored, and no log line holds a token or its secret.
  std::string store;
  for (const auto& entry : fs::directory_iterator(data)) {
    if (entry.path().filename().string().rfind("covplan.sqlite", 0) == 0) {
      store += Slurp(entry.path());
    }
  }
  ASSERT_FALSE(store.empty());
  const std::string log_text = Slurp(log);
  ASSERT_FALSE(log_text.empty());
  for (const std::string& token : {alpha, beta, forged, wrong_secret}) {
    const std::string secret = token.substr(21);
    EXPECT_EQ(store.find(secret), std::string::npos) << "a secret in the store";
    EXPECT_EQ(log_text.find(secret), std::string::npos) << "a secret in the log";
  }
}

TEST(Auth, InsecureNoAuthWarns) {
  const std::string dir = testing_util::FreshDir("auth_off");
  const std::string log = dir + "/server.log";
  { Server server(dir + "/data", {}, log); }  // the helper passes --insecure-no-auth
  EXPECT_NE(Slurp(log).find("--insecure-no-auth"), std::string::npos);
}

}  // namespace
}  // namespace covplan
