// The server's transport credentials from its TLS flags.
//   no --tls-cert/--tls-key: plaintext (loopback, or behind a TLS-terminating proxy);
//   --tls-cert + --tls-key: TLS, the server proves who it is;
//   + --tls-client-ca: mutual TLS, every client must present a certificate chaining to that CA
//     (robots and backends with their own certificates), on top of the bearer tokens.
// Files are read once at start; a missing or non-PEM file is an error naming the flag.
#ifndef COVPLAN_SERVER_TLS_H_
#define COVPLAN_SERVER_TLS_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"

namespace grpc {
class ServerCredentials;
}  // namespace grpc

namespace covplan::server {

struct TlsFiles {
  std::string cert_file;       // PEM certificate chain, leaf first
  std::string key_file;        // PEM private key of the leaf
  std::string client_ca_file;  // PEM roots for client certificates; empty: none asked for
  bool enabled() const { return !cert_file.empty() || !key_file.empty(); }
};

absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(
    const TlsFiles& files);

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_TLS_H_
