// `covplan-server token create|list|revoke`: project access tokens in the job store, for an
// administrator (the server may be running: SQLite serialises). Output goes to stdout (the
// secret of a new token, printed once; the list), messages to stderr. Returns the exit code.
#ifndef COVPLAN_SERVER_TOKEN_ADMIN_H_
#define COVPLAN_SERVER_TOKEN_ADMIN_H_

#include <string>

#include "server/job_store.h"

namespace covplan::server {

struct TokenCommand {
  enum Action { kCreate, kList, kRevoke };
  Action action = kList;
  std::string project;  // kCreate: required; kList: only this project's (empty: all)
  std::string label;    // kCreate
  std::string id;       // kRevoke: a token id, or a whole token (its id is read from it)
};

int RunTokenCommand(const TokenCommand& command, JobStore& store);

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_TOKEN_ADMIN_H_
