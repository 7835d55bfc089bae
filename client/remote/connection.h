// How a client reaches covplan-server: the access token and, for servers started with
// --tls-cert, TLS. Shared by RemoteClient (the BIM side) and RobotSession (the robot side).
//
// Every empty field falls back to the environment, so a fleet or a container sets them once:
//   COVPLAN_TOKEN     the project's access token (sent as `authorization: Bearer <token>`)
//   COVPLAN_TLS_CA    PEM file of the roots the server's certificate must chain to; TLS is on
//                     when it is set
//   COVPLAN_TLS_CERT  PEM client certificate, for servers started with --tls-client-ca
//   COVPLAN_TLS_KEY   its private key
//   COVPLAN_TLS=1     TLS against the system's roots (a server with a public certificate)
#ifndef COVPLAN_CLIENT_REMOTE_CONNECTION_H_
#define COVPLAN_CLIENT_REMOTE_CONNECTION_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"

namespace grpc {
class Channel;
class ChannelCredentials;
}  // namespace grpc

namespace covplan::remote {

struct ConnectionOptions {
  std::string token;
  std::string tls_ca_file;
  std::string tls_cert_file;
  std::string tls_key_file;
  bool tls = false;
};

// Plaintext (unless the environment says otherwise) with this token.
ConnectionOptions WithToken(std::string token);

// The options with the environment filled in where a field is empty.
ConnectionOptions WithEnvironment(ConnectionOptions options);

// Insecure credentials without TLS; SSL credentials with the files' contents otherwise.
// InvalidArgument for a certificate without its key (or the reverse), NotFound for a file that
// cannot be read, InvalidArgument for one that is not PEM.
absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> MakeChannelCredentials(
    const ConnectionOptions& resolved);

// The channel both clients use: keepalive pings every 20 s (through NAT and Wi-Fi access
// points), reconnect backoff from 0.1 s up to 5 s (gRPC's default grows to 120 s: a robot would
// wait minutes after a Wi-Fi drop or a server restart), 64 MiB messages. When the options
// cannot be used, `status` says why and the channel must not be used.
std::shared_ptr<grpc::Channel> MakeChannel(const std::string& address,
                                           const ConnectionOptions& resolved, absl::Status* status);

}  // namespace covplan::remote

#endif  // COVPLAN_CLIENT_REMOTE_CONNECTION_H_
