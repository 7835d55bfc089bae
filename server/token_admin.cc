#include "server/token_admin.h"

#include <cstdio>

#include "server/auth.h"
#include "server/resource_names.h"

namespace covplan::server {

int RunTokenCommand(const TokenCommand& c, JobStore& store) {
  switch (c.action) {
    case TokenCommand::kCreate: {
      if (!ValidProjectId(c.project)) {
        std::fprintf(stderr,
                     "covplan-server: --project must be 1-63 letters, digits, '-' or '_'\n");
        return 2;
      }
      auto issued = IssueToken(&store, c.project, c.label);
      if (!issued.ok()) {
        std::fprintf(stderr, "covplan-server: %s\n",
                     std::string(issued.status().message()).c_str());
        return 1;
      }
      std::printf("%s\n", issued->token.c_str());  // the only time the secret is shown
      std::fprintf(stderr, "token %s for project %s; keep it secret, it is not stored\n",
                   issued->id.c_str(), c.project.c_str());
      return 0;
    }
    case TokenCommand::kList:
      for (const auto& t : store.ListTokens(c.project)) {
        std::printf("%s  %s  %s%s\n", t.id.c_str(), t.project.c_str(),
                    t.revoked ? "REVOKED" : "active",
                    t.label.empty() ? "" : ("  " + t.label).c_str());
      }
      return 0;
    case TokenCommand::kRevoke: {
      std::string id = c.id;
      if (id.rfind("cvp_", 0) == 0) id = id.substr(4, 16);  // a whole token names its id
      if (auto st = store.RevokeToken(id); !st.ok()) {
        std::fprintf(stderr, "covplan-server: %s\n", std::string(st.message()).c_str());
        return 1;
      }
      std::printf("revoked %s\n", id.c_str());
      return 0;
    }
  }
  return 2;
}

}  // namespace covplan::server
