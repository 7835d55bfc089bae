// The covplan CLI's subcommands. Each registers its options on the app and returns a runner
// that the main function calls after parsing; a runner returns the process exit code.
#ifndef COVPLAN_CLIENT_CLI_COMMANDS_H_
#define COVPLAN_CLIENT_CLI_COMMANDS_H_

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "client/flags/flags.h"
#include "client/remote/connection.h"
#include "covplan/v1/plan.pb.h"

namespace covplan::cli {

using Runner = std::function<int()>;

Runner AddConvertCommand(flags::Command app);
Runner AddGenerateCommand(flags::Command app);
Runner AddViewpointsCommand(flags::Command app);
Runner AddPlanCommand(flags::Command app);

Runner AddUploadCommand(flags::Command app);
Runner AddModelsCommand(flags::Command app);
Runner AddJobsCommand(flags::Command app);
Runner AddJobCommand(flags::Command app);
Runner AddSweepCommand(flags::Command app);
Runner AddHealthCommand(flags::Command app);

// --server and how to reach it: --tls, --tls-ca, --tls-cert, --tls-key (the token comes from
// $COVPLAN_TOKEN only, never the command line, where `ps` would show it).
struct ServerFlags {
  std::string address;
  remote::ConnectionOptions connection;
};
void AddServerFlags(flags::Command app, ServerFlags& server_flags, bool required,
                    const std::string& help);

// `covplan plan --server`: submit, watch, fetch and write plan.json and route.ply.
int RunRemotePlan(const ServerFlags& server, const std::string& model,
                  const v1::PlanOptions& options, const std::string& request_id,
                  const std::string& out, bool json, bool quiet);

// Writes the files of a plan (name, bytes) into `out`, each one atomically (a temporary file
// renamed over it), then removes what an earlier plan wrote there and this one did not (the
// names listed in out/.covplan-plan-files, and plan_storey_N.png of earlier versions), so the
// folder never mixes two plans' maps once it is written; other files are left alone. Exit code
// 0, or 1 with a message.
int WritePlanFiles(const std::string& out,
                   const std::vector<std::pair<std::string, std::string>>& files);

// Prints "covplan: error: <message>" to stderr and returns exit code 1.
int Fail(const std::string& message);

}  // namespace covplan::cli

#endif  // COVPLAN_CLIENT_CLI_COMMANDS_H_
