#include "server/tls.h"

#include <grpcpp/security/server_credentials.h>

#include "core/util/pem_file.h"

namespace covplan::server {

absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(
    const TlsFiles& files) {
  if (!files.enabled()) {
    if (!files.client_ca_file.empty()) {
      return absl::InvalidArgumentError("--tls-client-ca needs --tls-cert and --tls-key");
    }
    return grpc::InsecureServerCredentials();
  }
  if (files.cert_file.empty() || files.key_file.empty()) {
    return absl::InvalidArgumentError("TLS needs both --tls-cert and --tls-key");
  }
  auto cert = ReadCertificatePem(files.cert_file, "--tls-cert");
  if (!cert.ok()) return cert.status();
  auto key = ReadPrivateKeyPem(files.key_file, "--tls-key");
  if (!key.ok()) return key.status();
  if (auto s = CheckKeyMatchesCertificate(*cert, *key, "--tls-key", "--tls-cert"); !s.ok()) {
    return s;
  }
  grpc::SslServerCredentialsOptions ssl;
  ssl.pem_key_cert_pairs.push_back({*std::move(key), *std::move(cert)});
  if (!files.client_ca_file.empty()) {
    auto ca = ReadCertificatePem(files.client_ca_file, "--tls-client-ca");
    if (!ca.ok()) return ca.status();
    ssl.pem_root_certs = *std::move(ca);
    ssl.client_certificate_request = GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
  }
  return grpc::SslServerCredentials(ssl);
}

}  // namespace covplan::server
