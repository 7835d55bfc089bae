// The command-line flags of ConnectionOptions, shared by `covplan` and `covplan-robot`:
// --tls, --tls-ca, --tls-cert, --tls-key. Flags left out fall back to the COVPLAN_TLS* variables
// in the clients (connection.h's WithEnvironment), not here. The token has no flag: it comes from
// $COVPLAN_TOKEN only, since `ps` shows a command line to everyone.
#ifndef COVPLAN_CLIENT_REMOTE_CONNECTION_FLAGS_H_
#define COVPLAN_CLIENT_REMOTE_CONNECTION_FLAGS_H_

#include "client/flags/flags.h"
#include "client/remote/connection.h"

namespace covplan::remote {

inline void AddConnectionFlags(flags::Command app, ConnectionOptions& c) {
  app.Flag("--tls", c.tls, "TLS, the server's certificate checked against the system's roots");
  app.Option("--tls-ca", c.tls_ca_file,
             "TLS, the server's certificate checked against this PEM CA (or the server's "
             "own self-signed certificate)");
  app.Option("--tls-cert", c.tls_cert_file,
             "PEM client certificate, for servers that require one (mutual TLS)");
  app.Option("--tls-key", c.tls_key_file, "PEM private key of --tls-cert");
}

}  // namespace covplan::remote

#endif  // COVPLAN_CLIENT_REMOTE_CONNECTION_FLAGS_H_
