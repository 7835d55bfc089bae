// The remote subcommands: talk to a covplan-server through client/remote's RemoteClient.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <set>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "client/cli/commands.h"
#include "client/cli/model_flags.h"
#include "client/cli/viewpoint_flags.h"
#include "client/remote/connection_flags.h"
#include "client/remote/remote_client.h"
#include "core/plan/plan_export.h"
#include "core/util/file_io.h"
#include "covplan/v1/service.pb.h"

namespace covplan::cli {
namespace {

namespace fs = std::filesystem;

void AddServer(flags::Command app, ServerFlags& server) {
  AddServerFlags(app, server, /*required=*/true, "covplan-server address host:port");
}

void PrintJob(const v1::Job& j) {
  std::printf("%s  %s  %s %3.0f %%%s%s\n", j.name().c_str(), v1::Job::State_Name(j.state()).c_str(),
              j.stage().c_str(), 100 * j.fraction_done(),
              j.error().empty() ? "" : "  error: ", j.error().c_str());
}

}  // namespace

void AddServerFlags(flags::Command app, ServerFlags& server_flags, bool required,
                    const std::string& help) {
  flags::Opt server = app.Option("--server", server_flags.address, help);
  if (required) server.Required();
  remote::AddConnectionFlags(app, server_flags.connection);
}

int WritePlanFiles(const std::string& out,
                   const std::vector<std::pair<std::string, std::string>>& files) {
  // Only plain names covplan gives its files: letters, digits, '_', '-' and '.', not leading.
  auto plain = [](const std::string& name) {
    return !name.empty() && name[0] != '.' && name.size() <= 128 &&
           std::all_of(name.begin(), name.end(), [](char c) {
             return absl::ascii_isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' ||
                    c == '.';
           });
  };
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) return Fail("cannot create output folder " + out + ": " + ec.message());
  std::set<std::string> written;
  for (const auto& [name, bytes] : files) {
    if (!plain(name)) continue;  // a server's name that is not a plain file name
    if (auto s = WriteFileAtomic((fs::path(out) / name).string(), bytes); !s.ok()) {
      return Fail(std::string(s.message()));
    }
    written.insert(name);
  }
  // What an earlier plan left: the names its list gives; without a list (a folder of a version
  // before the list), its storey maps.
  const fs::path list = fs::path(out) / ".covplan-plan-files";
  std::set<std::string> stale;
  if (auto before = ReadFile(list.string()); before.ok()) {
    for (absl::string_view line : absl::StrSplit(*before, '\n', absl::SkipEmpty())) {
      stale.insert(std::string(line));
    }
  } else {
    auto storey_map = [](absl::string_view name) {  // plan_storey_<digits>.png
      if (!absl::ConsumePrefix(&name, "plan_storey_") || !absl::ConsumeSuffix(&name, ".png")) {
        return false;
      }
      return !name.empty() && std::all_of(name.begin(), name.end(), absl::ascii_isdigit);
    };
    for (fs::directory_iterator it(out, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      if (it->is_regular_file(ec) && storey_map(name)) stale.insert(name);
    }
  }
  for (const std::string& name : stale) {
    if (plain(name) && !written.contains(name)) fs::remove(fs::path(out) / name, ec);
  }
  std::string names;
  for (const std::string& name : written) names += name + "\n";
  if (auto s = WriteFileAtomic(list.string(), names); !s.ok()) {
    return Fail(std::string(s.message()));
  }
  return 0;
}

Runner AddUploadCommand(flags::Command app) {
  struct Options {
    ServerFlags server;
    std::string project, file, robot, target_ids_file, doors = "open";
    std::vector<std::string> element_patterns, storeys, ifc_classes;
    bool wait = false, furniture_targets = false, site_terrain = false;
  };
  auto o = std::make_shared<Options>();
  AddServer(app, o->server);
  app.Option("--project", o->project, "project id").Required();
  app.Option("file", o->file, "model file").Required();
  app.Option("--robot", o->robot, "robot profile the bundle is built for (default spot)");
  app.Option("--target-elements", o->element_patterns,
             "cover only elements whose whole name matches this RE2 regex (repeatable)");
  app.Option("--target-storeys", o->storeys,
             "cover only these storeys: names (IFC: the IfcBuildingStorey) or indices")
      .Delimiter(',');
  app.Option("--target-class", o->ifc_classes,
             "IFC: cover only elements of these classes (IfcWall also takes its standard case)")
      .Delimiter(',');
  app.Option("--target-ids", o->target_ids_file,
             "IFC: cover only the elements whose GlobalIds this file lists");
  app.Option("--doors", o->doors, "IFC: open (door leaves left out) or closed")
      .OneOf({"open", "closed"})
      .ShowDefault();
  app.Flag("--furniture-targets", o->furniture_targets, "IFC: furniture is a target too");
  app.Flag("--site-terrain", o->site_terrain, "IFC: keep the IfcSite terrain");
  app.Flag("--wait", o->wait, "wait until the conversion has finished");
  return [o]() {
    v1::UploadHeader conversion;
    conversion.set_robot(o->robot);
    auto* target = conversion.mutable_target();
    for (const auto& p : o->element_patterns) target->add_element_patterns(p);
    for (const auto& s : o->storeys) {
      int index = 0;
      if (absl::SimpleAtoi(s, &index)) {
        target->add_storeys(index);
      } else {
        target->add_storey_names(s);
      }
    }
    for (const auto& c : o->ifc_classes) target->add_ifc_classes(c);
    if (!o->target_ids_file.empty()) {
      auto text = ReadFile(o->target_ids_file);
      if (!text.ok()) return Fail(std::string(text.status().message()));
      for (const auto& id : ExtractGlobalIds(*text)) target->add_global_ids(id);
      if (target->global_ids().empty()) {
        return Fail("--target-ids " + o->target_ids_file + " holds no IFC GlobalId");
      }
    }
    conversion.set_doors(o->doors == "closed" ? v1::DOORS_CLOSED : v1::DOORS_OPEN);
    conversion.set_furniture_targets(o->furniture_targets);
    conversion.set_site_terrain(o->site_terrain);
    remote::RemoteClient client(o->server.address, o->server.connection);
    auto m = client.Upload(o->project, o->file, conversion);
    if (!m.ok()) return Fail(std::string(m.status().message()));
    if (o->wait) {
      m = client.WaitForModel(m->name(), 1800);
      if (!m.ok()) return Fail(std::string(m.status().message()));
      std::fprintf(stderr, "%s %s%s\n", m->name().c_str(),
                   v1::Model::State_Name(m->state()).c_str(),
                   m->failure_reason().empty() ? "" : (": " + m->failure_reason()).c_str());
      if (m->state() != v1::Model::READY) return 1;
    }
    std::printf("%s\n", m->name().c_str());  // the last line: the model's name
    return 0;
  };
}

Runner AddModelsCommand(flags::Command app) {
  struct Options {
    ServerFlags server;
    std::string project;
  };
  auto o = std::make_shared<Options>();
  AddServer(app, o->server);
  app.Option("--project", o->project, "project id").Required();
  return [o]() {
    remote::RemoteClient client(o->server.address, o->server.connection);
    auto models = client.ListModels(o->project);
    if (!models.ok()) return Fail(std::string(models.status().message()));
    for (const auto& m : *models) {
      std::printf("%s  %s  %s  %llu bytes%s%s\n", m.name().c_str(),
                  v1::Model::State_Name(m.state()).c_str(), m.file_name().c_str(),
                  static_cast<unsigned long long>(m.size_bytes()),
                  m.failure_reason().empty() ? "" : "  ", m.failure_reason().c_str());
    }
    return 0;
  };
}

Runner AddHealthCommand(flags::Command app) {
  struct Options {
    ServerFlags server;
    double timeout_s = 3;
  };
  auto o = std::make_shared<Options>();
  AddServer(app, o->server);
  app.Option("--timeout", o->timeout_s, "seconds to wait for the answer").ShowDefault();
  return [o]() {
    remote::RemoteClient client(o->server.address, o->server.connection, o->timeout_s);
    auto serving = client.Serving();
    if (!serving.ok()) return Fail(std::string(serving.status().message()));
    std::printf("%s\n", *serving ? "SERVING" : "NOT_SERVING");
    return *serving ? 0 : 1;
  };
}

Runner AddJobsCommand(flags::Command app) {
  struct Options {
    ServerFlags server;
    std::string project;
  };
  auto o = std::make_shared<Options>();
  AddServer(app, o->server);
  app.Option("--project", o->project, "project id").Required();
  return [o]() {
    remote::RemoteClient client(o->server.address, o->server.connection);
    auto jobs = client.ListJobs(o->project);
    if (!jobs.ok()) return Fail(std::string(jobs.status().message()));
    for (const auto& j : *jobs) PrintJob(j);
    return 0;
  };
}

Runner AddJobCommand(flags::Command app) {
  struct Options {
    ServerFlags server;
    std::string action, job, out;
  };
  auto o = std::make_shared<Options>();
  AddServer(app, o->server);
  app.Option("action", o->action,
             "get, watch, cancel, delete (a finished job, its plan and files), or plan (write "
             "the job's plan.json and route.ply to --out)")
      .Required()
      .OneOf({"get", "watch", "cancel", "delete", "plan"});
  app.Option("job", o->job, "job name projects/P/jobs/J").Required();
  app.Option("--out,-o", o->out, "plan: output folder").ShowDefault();
  return [o]() {
    remote::RemoteClient client(o->server.address, o->server.connection);
    if (o->action == "plan") {
      auto files = client.GetPlanFiles(o->job);
      if (!files.ok()) return Fail(std::string(files.status().message()));
      const std::string out = o->out.empty() ? "." : o->out;
      if (auto s = WritePlanFiles(out, *files); s != 0) return s;
      std::printf("wrote %zu files to %s\n", files->size(), out.c_str());
      return 0;
    }
    if (o->action == "delete") {
      if (auto s = client.DeleteJob(o->job); !s.ok()) return Fail(std::string(s.message()));
      std::printf("deleted %s\n", o->job.c_str());
      return 0;
    }
    absl::StatusOr<v1::Job> j;
    if (o->action == "get") j = client.GetJob(o->job);
    if (o->action == "cancel") j = client.CancelJob(o->job);
    if (o->action == "watch") j = client.Watch(o->job, PrintJob, 24 * 3600);
    if (!j.ok()) return Fail(std::string(j.status().message()));
    if (o->action != "watch") PrintJob(*j);
    return j->state() == v1::Job::FAILED ? 1 : 0;
  };
}

Runner AddSweepCommand(flags::Command app) {
  struct Options {
    ServerFlags server;
    std::string model;
    std::vector<uint32_t> min_rewards;
    std::vector<double> overlaps, spacings;
    std::vector<std::string> selectors, tsps;
  };
  auto o = std::make_shared<Options>();
  AddServer(app, o->server);
  app.Option("model", o->model, "model name projects/P/models/M").Required();
  auto base = AddViewpointFlags(app, /*with_route=*/true);
  app.Option("--min-rewards", o->min_rewards, "axis: minimum rewards").Delimiter(',');
  app.Option("--overlaps", o->overlaps, "axis: overlap factors").Delimiter(',');
  app.Option("--spacings", o->spacings, "axis: candidate spacings, m").Delimiter(',');
  app.Option("--selectors", o->selectors, "axis: selectors").Delimiter(',');
  app.Option("--tsps", o->tsps, "axis: TSP solvers").Delimiter(',');
  return [o, base]() {
    auto options = ToPlanOptions(*base);
    if (!options.ok()) return Fail(std::string(options.status().message()));
    v1::SweepAxes axes;
    for (auto v : o->min_rewards) axes.add_min_reward(v);
    for (auto v : o->overlaps) axes.add_overlap_factor(v);
    for (auto v : o->spacings) axes.add_candidate_spacing_m(v);
    for (const auto& v : o->selectors) axes.add_selector(v);
    for (const auto& v : o->tsps) axes.add_tsp(v);
    remote::RemoteClient client(o->server.address, o->server.connection);
    auto job = client.CreateSweep(o->model, *options, axes);
    if (!job.ok()) return Fail(std::string(job.status().message()));
    auto done = client.Watch(job->name(), nullptr, 24 * 3600);
    if (!done.ok()) return Fail(std::string(done.status().message()));
    if (done->state() != v1::Job::SUCCEEDED) return Fail(done->error());
    const auto& t = done->sweep_result();
    std::printf("%-22s %10s %8s %8s %6s %10s %10s %8s\n", "selector", "min_reward", "overlap",
                "spacing", "tsp", "viewpoints", "coverage", "path_m");
    for (const auto& r : t.rows()) {
      const auto& p = r.options();
      if (!r.error().empty()) {
        std::printf("%-22s %10u %8.2f %8.2f %6s  error: %s\n", p.selector().c_str(), p.min_reward(),
                    p.overlap_factor(), p.candidate_spacing_m(), p.tsp().c_str(),
                    r.error().c_str());
        continue;
      }
      std::printf("%-22s %10u %8.2f %8.2f %6s %10u %9.2f%% %8.1f\n", p.selector().c_str(),
                  p.min_reward(), p.overlap_factor(), p.candidate_spacing_m(), p.tsp().c_str(),
                  r.viewpoint_count(), 100 * r.coverage_ratio(), r.path_length_m());
    }
    std::printf("%d rows, %u reward computations\n", t.rows_size(), t.reward_computations());
    return 0;
  };
}

int RunRemotePlan(const ServerFlags& server, const std::string& model,
                  const v1::PlanOptions& options, const std::string& request_id,
                  const std::string& out, bool json, bool quiet) {
  remote::RemoteClient client(server.address, server.connection);
  auto job = client.CreatePlanJob(model, options, request_id);
  if (!job.ok()) return Fail(std::string(job.status().message()));
  if (!quiet && !json) std::fprintf(stderr, "job %s\n", job->name().c_str());
  auto done = client.Watch(
      job->name(),
      [&](const v1::Job& j) {
        if (!quiet && !json) {
          std::string items;
          if (j.stage_items_total() > 0) {
            items = absl::StrFormat("  %d of %d %s", j.stage_items_done(), j.stage_items_total(),
                                    j.stage_items_unit());
          }
          char left[48] = "";
          if (j.remaining_s() > 0) {
            std::snprintf(left, sizeof left, "  about %.0f s left", j.remaining_s());
          }
          std::fprintf(stderr, "  %-12s %-14s %3.0f %%%s%s\n",
                       v1::Job::State_Name(j.state()).c_str(), j.stage().c_str(),
                       100 * j.fraction_done(), items.c_str(), left);
        }
      },
      24 * 3600);
  if (!done.ok()) return Fail(std::string(done.status().message()));
  if (done->state() != v1::Job::SUCCEEDED) {
    return Fail(absl::StrFormat("job %s %s: %s", done->name(), v1::Job::State_Name(done->state()),
                                done->error()));
  }
  auto plan = client.GetPlan(done->name());
  if (!plan.ok()) return Fail(std::string(plan.status().message()));
  const std::string json_text = PlanToJson(*plan);
  if (!out.empty()) {
    auto files = client.GetPlanFiles(done->name());
    if (!files.ok()) return Fail(std::string(files.status().message()));
    if (auto s = WritePlanFiles(out, *files); s != 0) return s;
  }
  if (json) {
    std::printf("%s\n", json_text.c_str());
  } else {
    const auto& m = plan->metrics();
    std::printf("job %s: %u viewpoints, coverage %.2f %%, path length %.1f m%s%s\n",
                done->name().c_str(), m.viewpoint_count(), 100 * m.coverage_ratio(),
                m.path_length_m(), out.empty() ? "" : ", written to ", out.c_str());
  }
  return 0;
}

}  // namespace covplan::cli
