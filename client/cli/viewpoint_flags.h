// The options of the viewpoint stage (start, sensor, candidates, visibility chain, selection),
// shared by `covplan viewpoints` and `covplan plan`.
#ifndef COVPLAN_CLIENT_CLI_VIEWPOINT_FLAGS_H_
#define COVPLAN_CLIENT_CLI_VIEWPOINT_FLAGS_H_

#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "core/viewpoints/viewpoint_stage.h"

namespace covplan::cli {

struct ViewpointFlags {
  std::string start, sensor, selector = "greedy", checks;
  ViewpointRequest request;
};

std::shared_ptr<ViewpointFlags> AddViewpointFlags(CLI::App& app);
// The request for this bundle (the sensor defaults to the robot's).
absl::StatusOr<ViewpointRequest> ToViewpointRequest(const ViewpointFlags& flags,
                                                    const ModelBundle& bundle);

}  // namespace covplan::cli

#endif  // COVPLAN_CLIENT_CLI_VIEWPOINT_FLAGS_H_
