// covplan: plan inspection routes from a building model (see `covplan --help`).
#include <cstdio>
#include <vector>

#include "client/cli/commands.h"
#include "core/model/mesh_loader.h"
#include "core/util/huge_pages.h"

namespace covplan::cli {

int Fail(const std::string& message) {
  std::fprintf(stderr, "covplan: error: %s\n", message.c_str());
  return 1;
}

}  // namespace covplan::cli

int main(int argc, char** argv) {
  covplan::ReexecWithHugePages(argv);  // first: it may start the program again
  using covplan::flags::Command;
  covplan::flags::Program program(
      "covplan: coverage path planning for construction progress monitoring robots.\n"
      "Converts a building model (" +
      covplan::SupportedFormats() +
      ")\ninto the planning representations and plans where the robot must stop and how it "
      "drives there.");
  program.root().RequireSubcommand();
  const struct {
    const char* name;
    const char* help;
    covplan::cli::Runner (*add)(Command);
  } subcommands[] = {
      {"plan", "plan viewpoints and the route through them, from a mesh in one command",
       covplan::cli::AddPlanCommand},
      {"convert", "convert a building model into a cached ModelBundle",
       covplan::cli::AddConvertCommand},
      {"viewpoints", "choose the viewpoints that cover the target surfaces (set cover)",
       covplan::cli::AddViewpointsCommand},
      {"generate", "write a synthetic test building (OBJ)", covplan::cli::AddGenerateCommand},
      {"upload", "upload a model to a covplan-server (prints its name last)",
       covplan::cli::AddUploadCommand},
      {"models", "list a project's models on a covplan-server", covplan::cli::AddModelsCommand},
      {"jobs", "list a project's planning jobs on a covplan-server", covplan::cli::AddJobsCommand},
      {"job", "get, watch or cancel a planning job on a covplan-server",
       covplan::cli::AddJobCommand},
      {"sweep", "run a parameter sweep on a covplan-server and print its table",
       covplan::cli::AddSweepCommand},
      {"health", "ask a covplan-server's gRPC health service; exit 0 only when SERVING",
       covplan::cli::AddHealthCommand}};
  std::vector<std::pair<Command, covplan::cli::Runner>> commands;
  for (const auto& c : subcommands) {
    Command sub = program.Subcommand(c.name, c.help);
    commands.emplace_back(sub, c.add(sub));
  }
  if (const int code = program.Parse(argc, argv); code >= 0) return code;
  for (auto& [sub, run] : commands) {
    if (sub.parsed()) return run();
  }
  return 1;
}
