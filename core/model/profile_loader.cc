#include "core/model/profile_loader.h"

#include <google/protobuf/util/json_util.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "absl/strings/str_format.h"
#include "core/util/file_io.h"

namespace covplan {
namespace {

namespace fs = std::filesystem;

template <typename Message>
absl::StatusOr<Message> LoadProfile(const std::string& name_or_path, const std::string& kind) {
  std::string path = name_or_path;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    path = (fs::path(DataDir()) / (kind + "s") / (name_or_path + ".json")).string();
  }
  auto text = ReadFile(path);
  if (!text.ok()) {
    return absl::NotFoundError(
        absl::StrFormat("unknown %s profile '%s' (looked for %s)", kind, name_or_path, path));
  }
  Message message;
  google::protobuf::util::JsonParseOptions options;
  const auto status = google::protobuf::util::JsonStringToMessage(*text, &message, options);
  if (!status.ok()) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s profile %s is not valid: %s", kind, path, status.ToString()));
  }
  return message;
}

// The names of the data directory's profiles of a kind (its <kind>s/*.json), sorted.
std::vector<std::string> ProfileNames(const std::string& kind) {
  std::vector<std::string> names;
  std::error_code ec;
  for (fs::directory_iterator it(fs::path(DataDir()) / (kind + "s"), ec), end; !ec && it != end;
       it.increment(ec)) {
    const std::string stem = it->path().stem().string();
    if (it->path().extension() == ".json" && IsProfileName(stem)) names.push_back(stem);
  }
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace

std::vector<v1::RobotProfile> ListRobotProfiles() {
  std::vector<v1::RobotProfile> out;
  for (const auto& name : ProfileNames("robot")) {
    if (auto p = LoadRobotProfile(name); p.ok()) out.push_back(*std::move(p));
  }
  return out;
}

std::vector<v1::SensorProfile> ListSensorProfiles() {
  std::vector<v1::SensorProfile> out;
  for (const auto& name : ProfileNames("sensor")) {
    if (auto p = LoadSensorProfile(name); p.ok()) out.push_back(*std::move(p));
  }
  return out;
}

std::string DataDir() { return SharePath("COVPLAN_DATA_DIR", "data"); }

absl::StatusOr<v1::RobotProfile> LoadRobotProfile(const std::string& name_or_path) {
  auto robot = LoadProfile<v1::RobotProfile>(name_or_path, "robot");
  if (!robot.ok()) return robot.status();
  if (auto s = ValidateRobotProfile(*robot); !s.ok()) return s;
  return robot;
}

absl::StatusOr<v1::SensorProfile> LoadSensorProfile(const std::string& name_or_path) {
  auto sensor = LoadProfile<v1::SensorProfile>(name_or_path, "sensor");
  if (!sensor.ok()) return sensor.status();
  if (auto s = ValidateSensorProfile(*sensor); !s.ok()) return s;
  return sensor;
}

bool IsProfileName(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  for (char c : name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_')) return false;
  }
  return true;
}

absl::Status ValidateRobotProfile(const v1::RobotProfile& r) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (!positive(r.footprint_length_m()) || !positive(r.footprint_width_m()) ||
      !positive(r.radius_m()) || !positive(r.height_m()) || !std::isfinite(r.max_step_m()) ||
      r.max_step_m() < 0 || !(r.max_slope_deg() > 0 && r.max_slope_deg() < 90)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "robot profile '%s': footprint %.2f x %.2f m, radius %.2f m, height %.2f m, step %.2f "
        "m, slope %.1f deg; sizes must be > 0, step >= 0 and slope in (0, 90)",
        r.name(), r.footprint_length_m(), r.footprint_width_m(), r.radius_m(), r.height_m(),
        r.max_step_m(), r.max_slope_deg()));
  }
  return absl::OkStatus();
}

absl::Status ValidateSensorProfile(const v1::SensorProfile& s) {
  if (!(s.horizontal_fov_deg() > 0 && s.horizontal_fov_deg() <= 360) ||
      !(s.vertical_min_deg() >= -90 && s.vertical_max_deg() <= 90 &&
        s.vertical_min_deg() < s.vertical_max_deg()) ||
      !(s.min_range_m() >= 0 && s.max_range_m() > s.min_range_m() &&
        std::isfinite(s.max_range_m()))) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "sensor profile '%s': FOV %.1f deg, vertical %.1f..%.1f deg, range %.2f..%.2f m; need "
        "0 < FOV <= 360, -90 <= min < max <= 90, 0 <= min range < max range",
        s.name(), s.horizontal_fov_deg(), s.vertical_min_deg(), s.vertical_max_deg(),
        s.min_range_m(), s.max_range_m()));
  }
  if (!(s.scan_time_s() >= 0) || !std::isfinite(s.scan_time_s())) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "sensor profile '%s': scan_time_s %g; need >= 0 seconds", s.name(), s.scan_time_s()));
  }
  return absl::OkStatus();
}

}  // namespace covplan
