// covplan: plan inspection routes from a building model (see `covplan --help`).
#include <cstdio>
#include <vector>

#include "client/cli/commands.h"
#include "core/model/mesh_loader.h"

namespace covplan::cli {

int Fail(const std::string& message) {
  std::fprintf(stderr, "covplan: error: %s\n", message.c_str());
  return 1;
}

}  // namespace covplan::cli

int main(int argc, char** argv) {
  CLI::App app{
      "covplan: coverage path planning for construction progress monitoring robots.\n"
      "Converts a building model (" +
      covplan::SupportedFormats() +
      ")\ninto the planning representations and plans where the robot must stop and how it "
      "drives there."};
  app.require_subcommand(1);
  std::vector<std::pair<CLI::App*, covplan::cli::Runner>> commands;
  auto* plan = app.add_subcommand(
      "plan", "plan viewpoints and the route through them, from a mesh in one command");
  commands.emplace_back(plan, covplan::cli::AddPlanCommand(*plan));
  auto* convert =
      app.add_subcommand("convert", "convert a building model into a cached ModelBundle");
  commands.emplace_back(convert, covplan::cli::AddConvertCommand(*convert));
  auto* viewpoints = app.add_subcommand(
      "viewpoints", "choose the viewpoints that cover the target surfaces (set cover)");
  commands.emplace_back(viewpoints, covplan::cli::AddViewpointsCommand(*viewpoints));
  auto* generate = app.add_subcommand("generate", "write a synthetic test building (OBJ)");
  commands.emplace_back(generate, covplan::cli::AddGenerateCommand(*generate));
  const struct {
    const char* name;
    const char* help;
    covplan::cli::Runner (*add)(CLI::App&);
  } remote[] = {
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
  for (const auto& r : remote) {
    auto* sub = app.add_subcommand(r.name, r.help);
    commands.emplace_back(sub, r.add(*sub));
  }
  CLI11_PARSE(app, argc, argv);
  for (auto& [sub, run] : commands) {
    if (sub->parsed()) return run();
  }
  return 1;
}
