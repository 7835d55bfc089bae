// TLS against the real server: certificates made by `openssl` in the test (a self-signed
// server certificate; a CA, a client certificate it signed and one it did not). A TLS server
// answers only clients that trust its certificate; with --tls-client-ca only clients with a
// certificate from that CA; bad TLS flags stop the server before it touches the data folder.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "client/remote/remote_client.h"
#include "client/robot/robot_session.h"
#include "covplan/v1/service.pb.h"
#include "tests/support/server_process.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

namespace fs = std::filesystem;
using remote::ConnectionOptions;
using remote::RemoteClient;

// Runs a shell command; returns its exit code and, in `out`, its stdout and stderr.
int Shell(const std::string& cmd, std::string* out = nullptr) {
  const testing_util::CommandResult r = testing_util::RunCommand(cmd + " 2>&1");
  if (out != nullptr) *out = r.out;
  return r.exit_code;
}

// P-256 keys: quick to make. Each certificate lives for a day.
struct Certificates {
  std::string dir;
  std::string server_cert, server_key;  // self-signed, for localhost and 127.0.0.1
  std::string other_cert, other_key;    // another self-signed one (a server nobody trusts)
  std::string ca_cert, ca_key;          // the client CA
  std::string client_cert, client_key;  // signed by the client CA
  std::string rogue_cert, rogue_key;    // a client certificate the CA did not sign
};

Certificates MakeCertificates(const std::string& dir) {
  Certificates c;
  c.dir = dir;
  const std::string key = " -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -days 1";
  auto self_signed = [&](const std::string& name, const std::string& subject,
                         const std::string& ext, std::string& cert, std::string& k) {
    cert = dir + "/" + name + ".pem";
    k = dir + "/" + name + ".key";
    std::string out;
    const int rc = Shell(
        "openssl req -x509" + key + " -subj " + subject + " -keyout " + k + " -out " + cert + ext,
        &out);
    EXPECT_EQ(rc, 0) << out;
  };
  self_signed("server", "/CN=localhost", " -addext subjectAltName=DNS:localhost,IP:127.0.0.1",
              c.server_cert, c.server_key);
  self_signed("other", "/CN=localhost", " -addext subjectAltName=DNS:localhost,IP:127.0.0.1",
              c.other_cert, c.other_key);
  self_signed("ca", "/CN=covplan-test-client-ca", "", c.ca_cert, c.ca_key);
  self_signed("rogue", "/CN=robot-rogue", "", c.rogue_cert, c.rogue_key);
  c.client_cert = dir + "/client.pem";
  c.client_key = dir + "/client.key";
  std::string out;
  EXPECT_EQ(Shell("openssl req" + key + " -subj /CN=robot-1 -keyout " + c.client_key + " -out " +
                      dir + "/client.csr",
                  &out),
            0)
      << out;
  EXPECT_EQ(Shell("openssl x509 -req -days 1 -in " + dir + "/client.csr -CA " + c.ca_cert +
                      " -CAkey " + c.ca_key + " -CAcreateserial -out " + c.client_cert,
                  &out),
            0)
      << out;
  return c;
}

ConnectionOptions Trusting(const std::string& ca) {
  ConnectionOptions o;
  o.tls_ca_file = ca;
  return o;
}

TEST(Tls, ServesOnlyClientsThatTrustItsCertificate) {
  const std::string dir = testing_util::FreshDir("tls_server");
  const Certificates c = MakeCertificates(dir);
  const std::string log = dir + "/server.log";
  Server server(dir + "/data", {"--tls-cert", c.server_cert, "--tls-key", c.server_key}, log, 0,
                Trusting(c.server_cert));

  RemoteClient trusted(server.address(), Trusting(c.server_cert), 10);
  auto serving = trusted.Serving();
  ASSERT_TRUE(serving.ok()) << serving.status();
  EXPECT_TRUE(*serving);
  auto model = trusted.Upload("alpha", testing_util::DataPath("artificial_building.obj"));
  ASSERT_TRUE(model.ok()) << model.status();
  auto models = trusted.ListModels("alpha");
  ASSERT_TRUE(models.ok()) << models.status();
  EXPECT_EQ(models->size(), 1u);

  // Plaintext to a TLS port: no HTTP/2 connection comes up.
  RemoteClient plaintext(server.address(), ConnectionOptions{}, 3);
  EXPECT_EQ(plaintext.ListModels("alpha").status().code(), absl::StatusCode::kUnavailable);
  // TLS, but trusting another certificate: the handshake fails.
  RemoteClient wrong_ca(server.address(), Trusting(c.other_cert), 3);
  EXPECT_EQ(wrong_ca.ListModels("alpha").status().code(), absl::StatusCode::kUnavailable);
  // A CA file that is not there: an error naming it, and no call made.
  RemoteClient missing(server.address(), Trusting(dir + "/nope.pem"), 3);
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(missing.status().message().find("nope.pem"), std::string::npos);
  EXPECT_EQ(missing.ListModels("alpha").status().code(), absl::StatusCode::kNotFound);
  // A certificate without its key.
  ConnectionOptions half = Trusting(c.server_cert);
  half.tls_cert_file = c.client_cert;
  EXPECT_EQ(RemoteClient(server.address(), half, 3).status().code(),
            absl::StatusCode::kInvalidArgument);

  // The failed handshakes did not hurt the server.
  auto again = trusted.ListModels("alpha");
  ASSERT_TRUE(again.ok()) << again.status();

  // The CLI with --tls-ca (and from $COVPLAN_TLS_CA).
  std::string out;
  EXPECT_EQ(Shell(std::string(COVPLAN_CLI_BIN) + " health --server " + server.address() +
                      " --tls-ca " + c.server_cert,
                  &out),
            0)
      << out;
  EXPECT_NE(out.find("SERVING"), std::string::npos) << out;
  EXPECT_EQ(Shell("COVPLAN_TLS_CA=" + c.server_cert + " " + COVPLAN_CLI_BIN +
                      " models --project alpha --server " + server.address(),
                  &out),
            0)
      << out;
  EXPECT_NE(out.find("artificial_building.obj"), std::string::npos) << out;
  EXPECT_NE(Shell(std::string(COVPLAN_CLI_BIN) + " health --timeout 2 --server " + server.address(),
                  &out),
            0)
      << "plaintext health check against a TLS server: " << out;
}

TEST(Tls, MutualTlsNeedsAClientCertificateFromTheCa) {
  const std::string dir = testing_util::FreshDir("tls_mutual");
  const Certificates c = MakeCertificates(dir);
  ConnectionOptions robot = Trusting(c.server_cert);
  robot.tls_cert_file = c.client_cert;
  robot.tls_key_file = c.client_key;
  Server server(
      dir + "/data",
      {"--tls-cert", c.server_cert, "--tls-key", c.server_key, "--tls-client-ca", c.ca_cert},
      dir + "/server.log", 0, robot);

  RemoteClient with_cert(server.address(), robot, 10);
  auto models = with_cert.ListModels("alpha");
  ASSERT_TRUE(models.ok()) << models.status();

  RemoteClient no_cert(server.address(), Trusting(c.server_cert), 3);
  EXPECT_EQ(no_cert.ListModels("alpha").status().code(), absl::StatusCode::kUnavailable);
  ConnectionOptions rogue = Trusting(c.server_cert);
  rogue.tls_cert_file = c.rogue_cert;
  rogue.tls_key_file = c.rogue_key;
  RemoteClient rogue_client(server.address(), rogue, 3);
  EXPECT_EQ(rogue_client.ListModels("alpha").status().code(), absl::StatusCode::kUnavailable);

  // The robot's stream over mutual TLS reaches the service (which knows no such job).
  robot::RobotSession session(server.address(), "projects/alpha/jobs/none", robot,
                              /*max_retries=*/1);
  v1::RobotUpdate update;
  update.mutable_position()->set_x(1);
  auto events = session.Send(update);
  EXPECT_EQ(events.status().code(), absl::StatusCode::kNotFound) << events.status();
  robot::RobotSession rogue_robot(server.address(), "projects/alpha/jobs/none", rogue, 1);
  EXPECT_EQ(rogue_robot.Send(update).status().code(), absl::StatusCode::kUnavailable);
}

TEST(Tls, BadTlsFlagsStopTheServerBeforeItTouchesTheDataFolder) {
  const std::string dir = testing_util::FreshDir("tls_flags");
  const Certificates c = MakeCertificates(dir);
  const std::string server = std::string(COVPLAN_SERVER_BIN) + " --insecure-no-auth --listen " +
                             "127.0.0.1:0 --data-dir " + dir + "/data";
  struct Case {
    std::string flags, message;
    int exit_code;
  };
  const Case cases[] = {
      {"--tls-cert " + c.server_cert, "needs both --tls-cert and --tls-key", 2},
      {"--tls-key " + c.server_key, "needs both --tls-cert and --tls-key", 2},
      {"--tls-client-ca " + c.ca_cert, "--tls-client-ca needs --tls-cert", 2},
      {"--tls-cert " + dir + "/missing.pem --tls-key " + c.server_key, "--tls-cert: cannot read",
       2},
      {"--tls-cert " + c.server_key + " --tls-key " + c.server_key, "is not a PEM CERTIFICATE", 2},
      {"--tls-cert " + c.server_cert + " --tls-key " + c.server_cert, "is not a PEM PRIVATE KEY",
       2},
      {"--tls-cert " + c.server_cert + " --tls-key " + c.server_key + " --tls-client-ca " +
           c.server_key,
       "--tls-client-ca", 2},
      // A key that belongs to another certificate.
      {"--tls-cert " + c.server_cert + " --tls-key " + c.other_key,
       "--tls-key is not the private key of --tls-cert's certificate", 2},
  };
  for (const Case& k : cases) {
    std::string out;
    EXPECT_EQ(Shell(server + " " + k.flags, &out), k.exit_code) << k.flags << "\n" << out;
    EXPECT_NE(out.find(k.message), std::string::npos) << k.flags << "\n" << out;
    EXPECT_FALSE(fs::exists(dir + "/data")) << k.flags;
  }
}

// A server restart (kill -9, then up again on the same port): the clients' next calls go
// through on a new TLS connection within a second; gRPC's own channel would keep failing its
// handshakes (grpc/grpc#33593).
TEST(Tls, ClientsReconnectAfterAServerRestart) {
  const std::string dir = testing_util::FreshDir("tls_restart");
  const Certificates c = MakeCertificates(dir);
  Server server(dir + "/data", {"--tls-cert", c.server_cert, "--tls-key", c.server_key},
                dir + "/server.log", 0, Trusting(c.server_cert));
  RemoteClient client(server.address(), Trusting(c.server_cert), 3);
  robot::RobotSession session(server.address(), "projects/alpha/jobs/none", Trusting(c.server_cert),
                              /*max_retries=*/6);
  v1::RobotUpdate update;
  update.mutable_position()->set_x(1);
  ASSERT_TRUE(client.ListModels("alpha").ok());
  EXPECT_EQ(session.Send(update).status().code(), absl::StatusCode::kNotFound);

  server.Stop(SIGKILL);
  EXPECT_EQ(client.ListModels("alpha").status().code(), absl::StatusCode::kUnavailable);
  server.Start();
  auto again = client.ListModels("alpha");
  for (int i = 0; i < 10 && !again.ok(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    again = client.ListModels("alpha");
  }
  EXPECT_TRUE(again.ok()) << again.status();
  // The robot's stream broke with the server; Send reconnects (new channel) by itself.
  EXPECT_EQ(session.Send(update).status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace covplan
