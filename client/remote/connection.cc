#include "client/remote/connection.h"

#include <grpcpp/create_channel.h>
#include <grpcpp/security/credentials.h>
#include <grpcpp/support/channel_arguments.h>

#include <cstdlib>

#include "core/util/pem_file.h"

namespace covplan::remote {
namespace {

void FromEnv(std::string& field, const char* name) {
  if (!field.empty()) return;
  if (const char* v = std::getenv(name); v != nullptr) field = v;
}

}  // namespace

ConnectionOptions WithToken(std::string token) {
  ConnectionOptions options;
  options.token = std::move(token);
  return options;
}

ConnectionOptions WithEnvironment(ConnectionOptions options) {
  FromEnv(options.token, "COVPLAN_TOKEN");
  FromEnv(options.tls_ca_file, "COVPLAN_TLS_CA");
  FromEnv(options.tls_cert_file, "COVPLAN_TLS_CERT");
  FromEnv(options.tls_key_file, "COVPLAN_TLS_KEY");
  if (const char* v = std::getenv("COVPLAN_TLS"); v != nullptr && std::string(v) == "1") {
    options.tls = true;
  }
  return options;
}

absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> MakeChannelCredentials(
    const ConnectionOptions& o) {
  const bool client_cert = !o.tls_cert_file.empty() || !o.tls_key_file.empty();
  if (!o.tls && o.tls_ca_file.empty() && !client_cert) return grpc::InsecureChannelCredentials();
  grpc::SslCredentialsOptions ssl;
  if (!o.tls_ca_file.empty()) {
    auto ca = ReadCertificatePem(o.tls_ca_file, "TLS CA");
    if (!ca.ok()) return ca.status();
    ssl.pem_root_certs = *std::move(ca);
  }  // else gRPC's default roots
  if (client_cert) {
    if (o.tls_cert_file.empty() || o.tls_key_file.empty()) {
      return absl::InvalidArgumentError(
          "a TLS client certificate needs both its certificate and its key file");
    }
    auto cert = ReadCertificatePem(o.tls_cert_file, "TLS client certificate");
    if (!cert.ok()) return cert.status();
    auto key = ReadPrivateKeyPem(o.tls_key_file, "TLS client key");
    if (!key.ok()) return key.status();
    if (auto s =
            CheckKeyMatchesCertificate(*cert, *key, "TLS client key", "TLS client certificate");
        !s.ok()) {
      return s;
    }
    ssl.pem_cert_chain = *std::move(cert);
    ssl.pem_private_key = *std::move(key);
  }
  return grpc::SslCredentials(ssl);
}

std::shared_ptr<grpc::Channel> MakeChannel(const std::string& address,
                                           const ConnectionOptions& resolved,
                                           absl::Status* status) {
  auto credentials = MakeChannelCredentials(resolved);
  *status = credentials.status();
  if (!credentials.ok()) credentials = grpc::InsecureChannelCredentials();
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, 20000);
  args.SetInt(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 100);
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 5000);
  return grpc::CreateCustomChannel(address, *credentials, args);
}

}  // namespace covplan::remote
