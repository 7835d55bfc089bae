// The covplan CLI's subcommands. Each registers its options on the app and returns a runner
// that the main function calls after parsing; a runner returns the process exit code.
#ifndef COVPLAN_CLIENT_CLI_COMMANDS_H_
#define COVPLAN_CLIENT_CLI_COMMANDS_H_

#include <CLI/CLI.hpp>
#include <functional>

namespace covplan::cli {

using Runner = std::function<int()>;

Runner AddConvertCommand(CLI::App& app);
Runner AddGenerateCommand(CLI::App& app);
Runner AddViewpointsCommand(CLI::App& app);
Runner AddPlanCommand(CLI::App& app);

// Prints "covplan: error: <message>" to stderr and returns exit code 1.
int Fail(const std::string& message);

}  // namespace covplan::cli

#endif  // COVPLAN_CLIENT_CLI_COMMANDS_H_
