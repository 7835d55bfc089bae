// Candidate viewpoints (paper §III-B). Positions: uniformly by area over the navmesh region
// reachable from the start (the original took mesh vertices, whose density follows the
// tessellation, not the floor); count = reachable area / spacing², at least min_count.
// Orientations: N = ceil(n · 360° / fov_h) yaws per position for overlap factor n > 0 (paper
// eq. 1), one (the mount's) for n = 0. Sensor pose = base pose ∘ mount, so the mount offset
// turns with the yaw (the original replaced the orientation and kept the offset).
#ifndef COVPLAN_CORE_VIEWPOINTS_CANDIDATE_GENERATOR_H_
#define COVPLAN_CORE_VIEWPOINTS_CANDIDATE_GENERATOR_H_

#include <vector>

#include "absl/status/statusor.h"
#include "core/model/model_bundle.h"
#include "core/viewpoints/sensor_model.h"

namespace covplan {

struct CandidateOptions {
  double spacing_m = 0.6;
  size_t min_count = 100;
  size_t max_count = 200000;
  double overlap_factor = 0.0;  // n of paper eq. 1
  double start_tolerance_m = 1.0;
  uint64_t seed = 0;
};

struct Candidate {
  Pose3 base;    // on the floor, yaw about z
  Pose3 sensor;  // base * mount
  uint32_t position_index = 0;
  int storey = 0;
  uint64_t polygon = 0;
};

struct CandidateSet {
  NavPoint start;  // the start, snapped to the navmesh
  double reachable_area_m2 = 0;
  size_t position_count = 0;
  std::vector<Candidate> candidates;
};

// How many candidates GenerateCandidates will make (positions x yaws), without making them: for
// checking a request's cost before it runs. The same errors as GenerateCandidates.
struct CandidateCount {
  NavPoint start;
  std::vector<uint64_t> reachable;  // polygons reachable from the start
  double reachable_area_m2 = 0;
  size_t position_count = 0;
  int yaws = 1;
  size_t candidates() const { return position_count * static_cast<size_t>(yaws); }
};
absl::StatusOr<CandidateCount> CountCandidates(const ModelBundle& bundle,
                                               const Eigen::Vector3f& start,
                                               const CandidateOptions& options,
                                               const SensorModel& sensor);

absl::StatusOr<CandidateSet> GenerateCandidates(const ModelBundle& bundle,
                                                const Eigen::Vector3f& start,
                                                const CandidateOptions& options,
                                                const SensorModel& sensor, const Pose3& mount);

// Candidates at the given floor points: `yaws` evenly spaced base yaws each, sensor = base ∘ mount.
std::vector<Candidate> CandidatesAt(const ModelBundle& bundle,
                                    const std::vector<NavPoint>& positions, int yaws,
                                    const Pose3& mount);

// Share of a navmesh polygon under a roof: of its centroid and the points halfway to its
// corners, those with model geometry straight above within 30 m (1 when the bundle has no rays).
double UnderRoofShare(const ModelBundle& bundle, const NavPolygon& polygon);

// Picks a start when the caller has none: on the lowest storey with walkable floor among those
// holding at least a quarter as many targets as the storey with most (else any), the connected
// region with the most walkable area under a roof (a ray straight up hits the model
// within 30 m), and in it the polygon centre nearest to that area's centre. A model without
// any roof falls back to the largest region.
absl::StatusOr<Eigen::Vector3f> DefaultStart(const ModelBundle& bundle);

}  // namespace covplan

#endif  // COVPLAN_CORE_VIEWPOINTS_CANDIDATE_GENERATOR_H_
