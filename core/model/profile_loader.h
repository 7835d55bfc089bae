// Robot and sensor profiles are JSON data files (the RobotProfile / SensorProfile messages with
// proto field names) in data/robots/ and data/sensors/. A profile is named either by a path to
// such a file or by its name, looked up in the data directory.
#ifndef COVPLAN_CORE_MODEL_PROFILE_LOADER_H_
#define COVPLAN_CORE_MODEL_PROFILE_LOADER_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "covplan/v1/profiles.pb.h"

namespace covplan {

// The data directory: $COVPLAN_DATA_DIR, else <exe>/../share/covplan/data (an installed covplan's
// and a build tree's, where CMake links it to the checkout's data/).
std::string DataDir();

absl::StatusOr<v1::RobotProfile> LoadRobotProfile(const std::string& name_or_path);
absl::StatusOr<v1::SensorProfile> LoadSensorProfile(const std::string& name_or_path);

// Every valid profile of the data directory, by name; files that do not load are left out.
std::vector<v1::RobotProfile> ListRobotProfiles();
std::vector<v1::SensorProfile> ListSensorProfiles();

// True for a data-directory profile name ("spot", "vlp16": letters, digits, '-', '_'), false
// for anything that could be a path. A service accepts only names: a client must not make the
// server read its files.
bool IsProfileName(const std::string& name);

// Checks the numbers a profile must have (positive sizes, slope in (0, 90), ...).
absl::Status ValidateRobotProfile(const v1::RobotProfile& robot);
absl::Status ValidateSensorProfile(const v1::SensorProfile& sensor);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_PROFILE_LOADER_H_
