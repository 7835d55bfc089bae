#include "server/execution_manager.h"

#include <atomic>
#include <chrono>
#include <random>

#include "absl/strings/str_format.h"
#include "core/plan/plan_export.h"
#include "core/util/utf8.h"
#include "core/util/vec3_proto.h"
#include "server/log.h"
#include "server/resource_names.h"

namespace covplan::server {
namespace {

// Session ids must stay unique across server restarts (saved sessions keep theirs).
std::string NewSessionId(const std::string& job) {
  static std::mutex mu;
  static std::mt19937_64 random{std::random_device{}()};
  std::lock_guard<std::mutex> lock(mu);
  return absl::StrFormat("%s/sessions/s%016x", job, random());
}

}  // namespace

absl::StatusOr<std::string> ExecutionManager::Open(const v1::RobotUpdate& first) {
  if (!first.session_id().empty()) {
    auto s = Find(first.session_id());
    if (!s.ok()) return s.status();
    return (*s)->id;
  }
  if (first.robot().size() > kMaxRobotNameBytes || !IsValidUtf8(first.robot()) ||
      std::any_of(first.robot().begin(), first.robot().end(),
                  [](char c) { return static_cast<unsigned char>(c) < 0x20 || c == 0x7F; })) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "robot must be a name of at most %d bytes of UTF-8 without control characters",
        kMaxRobotNameBytes));
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (auto room = CheckRoomLocked(ProjectOf(first.job())); !room.ok()) return room;
  }
  auto s = Build(first.job());
  if (!s.ok()) return s.status();
  (*s)->id = NewSessionId(first.job());
  (*s)->robot = first.robot();
  if (auto st = Save(**s, nullptr); !st.ok()) return st;
  Log(LogLevel::kInfo,
      absl::StrFormat("execution session %s opened for robot '%s'", (*s)->id, (*s)->robot), "",
      (*s)->job);
  {
    std::lock_guard<std::mutex> lock(mu_);
    sessions_[(*s)->id] = *s;
  }
  EvictIdle();
  return (*s)->id;
}

absl::Status ExecutionManager::CheckRoomLocked(const std::string& project) const {
  if (sessions_.size() >= limits_.max_sessions) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "this server holds %d robot sessions, its limit (--max-sessions); retry later",
        sessions_.size()));
  }
  size_t mine = 0;
  for (const auto& [id, s] : sessions_) mine += ProjectOf(id) == project;
  if (mine >= limits_.max_sessions_per_project) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "project %s has %d robot sessions open, its quota (--max-sessions-per-project)", project,
        mine));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::shared_ptr<ExecutionManager::Session>> ExecutionManager::Find(
    const std::string& id) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (auto it = sessions_.find(id); it != sessions_.end()) return it->second;
    if (auto room = CheckRoomLocked(ProjectOf(id)); !room.ok()) return room;
  }
  auto s = Resume(id);
  if (!s.ok()) return s.status();
  Log(LogLevel::kInfo, "execution session " + (*s)->id + " resumed from the job store", "",
      (*s)->job);
  std::lock_guard<std::mutex> lock(mu_);
  return sessions_.emplace((*s)->id, *s).first->second;  // another stream may have resumed it
}

void ExecutionManager::EvictIdle() {
  std::vector<std::shared_ptr<Session>> idle;
  {
    std::lock_guard<std::mutex> lock(mu_);
    const int64_t now = NowMs();
    for (const auto& [id, s] : sessions_) {
      std::unique_lock<std::mutex> session_lock(s->mu, std::try_to_lock);  // busy: not idle
      if (session_lock.owns_lock() && now - s->active_unix_ms >= idle_eviction_ms_) {
        idle.push_back(s);
      }
    }
  }
  for (const auto& s : idle) {
    std::lock_guard<std::mutex> session_lock(s->mu);
    if (s->evicted || NowMs() - s->active_unix_ms < idle_eviction_ms_) continue;  // woke up
    if (auto st = Save(*s, nullptr); !st.ok()) {  // kept in memory: nothing may be lost
      Log(LogLevel::kWarning,
          "execution session " + s->id + " not evicted: " + std::string(st.message()), "", s->job);
      continue;
    }
    Drop(*s);
  }
}

void ExecutionManager::Drop(Session& s) {
  std::lock_guard<std::mutex> lock(mu_);
  if (auto it = sessions_.find(s.id); it != sessions_.end() && it->second.get() == &s) {
    sessions_.erase(it);
  }
  s.evicted = true;
}

size_t ExecutionManager::session_count() {
  std::lock_guard<std::mutex> lock(mu_);
  return sessions_.size();
}

absl::StatusOr<std::shared_ptr<const ExecutionManager::JobView>> ExecutionManager::View(
    const std::string& job_name) {
  std::unique_lock<std::mutex> lock(views_mu_);
  for (;;) {
    if (auto it = views_.find(job_name); it != views_.end()) {
      if (auto view = it->second.lock()) return view;
    }
    if (computing_.insert(job_name).second) break;
    views_computed_.wait(lock);  // the first session of this job computes it
  }
  lock.unlock();
  const auto started = std::chrono::steady_clock::now();
  auto view = ComputeView(job_name);
  lock.lock();
  computing_.erase(job_name);
  views_computed_.notify_all();  // on failure, each waiting session tries (and reports) itself
  if (!view.ok()) return view.status();
  for (auto it = views_.begin(); it != views_.end();) {  // forget views no session uses
    it = it->second.expired() ? views_.erase(it) : std::next(it);
  }
  views_[job_name] = *view;
  recent_views_.push_back(*view);
  if (recent_views_.size() > 4) recent_views_.erase(recent_views_.begin());
  lock.unlock();
  Log(LogLevel::kInfo,
      absl::StrFormat(
          "execution view computed: %d viewpoints in %.0f ms", (*view)->plan.viewpoints_size(),
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started)
              .count()),
      "", job_name);
  return view;
}

absl::StatusOr<std::shared_ptr<const ExecutionManager::JobView>> ExecutionManager::ComputeView(
    const std::string& job_name) {
  auto job = store_->GetJob(job_name);
  if (!job.ok()) return job.status();
  if (job->state() != v1::Job::SUCCEEDED || job->has_sweep_axes()) {
    return absl::FailedPreconditionError(
        "job " + job_name + " has no plan to execute (it is not a SUCCEEDED plan job)");
  }
  auto plan = store_->GetPlan(job_name);
  if (!plan.ok()) return plan.status();
  auto bundle = models_->Bundle(job->model());
  if (bundle.status().code() == absl::StatusCode::kNotFound && !plan->model_key().empty()) {
    bundle = models_->BundleByKey(plan->model_key(), job->model());  // the model was deleted
  }
  if (!bundle.ok()) return bundle.status();
  if (!OriginOffset(**bundle).isZero()) {
    // Robot poses come in the model frame, the monitor works on the navmesh's: not joined yet.
    return absl::UnimplementedError(
        "this model lies far from its origin and was planned recentred; executing its plans "
        "through the service is not supported yet (export the model in local coordinates)");
  }
  auto v = std::make_shared<JobView>();
  v->bundle = *bundle;
  v->plan = *std::move(plan);
  // What each viewpoint sees, with the plan's sensor and visibility chain: the coverage lost
  // when a waypoint is skipped, recorded so far, and kept by a stop that must move.
  Context quiet;
  auto visibility = PlanVisibility::Compute(*v->bundle, v->plan, quiet);
  if (!visibility.ok()) return visibility.status();
  v->visibility = *std::move(visibility);
  auto layers = ExecutionLayers(*v->bundle, quiet);
  if (!layers.ok()) return layers.status();
  v->layers = *std::move(layers);
  return std::shared_ptr<const JobView>(std::move(v));
}

absl::StatusOr<std::shared_ptr<ExecutionManager::Session>> ExecutionManager::Build(
    const std::string& job_name) {
  auto view = View(job_name);
  if (!view.ok()) return view.status();
  auto s = std::make_shared<Session>();
  s->job = job_name;
  s->view = *view;
  MonitorOptions o;
  const auto& robot = s->view->bundle->manifest.params().robot();
  o.footprint_width_m = static_cast<float>(robot.footprint_width_m());
  o.obstacle_ttl_s = limits_.obstacle_ttl_s;
  s->monitor = std::make_unique<RouteMonitor>(s->view->layers, s->view->plan, o,
                                              s->view->visibility->Relocation());
  s->confirmed.assign(s->view->plan.viewpoints_size(), 0);
  s->recorded_target.assign(s->view->bundle->targets.size(), false);
  s->active_unix_ms = NowMs();
  return s;
}

absl::StatusOr<std::shared_ptr<ExecutionManager::Session>> ExecutionManager::Resume(
    const std::string& id) {
  auto saved = store_->GetSession(id);
  if (!saved.ok()) return saved.status();
  auto s = Build(saved->job());
  if (!s.ok()) return s.status();
  Session& r = **s;
  if (auto st = r.monitor->Restore(saved->monitor()); !st.ok()) return st;
  r.id = saved->session_id();
  r.robot = saved->robot();
  r.last_sequence = saved->last_sequence();
  r.pose = ToVector3f(saved->pose());
  r.have_pose = saved->have_pose();
  r.announced = saved->announced();
  r.done = saved->done();
  r.last_answer.assign(saved->last_answer().begin(), saved->last_answer().end());
  for (uint32_t t : saved->recorded_targets()) {
    if (t < r.recorded_target.size() && !r.recorded_target[t]) {
      r.recorded_target[t] = true;
      ++r.recorded;
    }
  }
  for (int k : saved->confirmed_waypoints()) {
    if (k >= 0 && k < static_cast<int>(r.confirmed.size()) && !r.confirmed[k]) {
      r.confirmed[k] = 1;
      ++r.confirmed_count;
    }
  }
  for (int k = 0; k < r.monitor->waypoint_count(); ++k) {  // skipped stops cover nothing now
    if (!r.monitor->skipped()[k]) continue;
    for (uint32_t t : r.view->visibility->visible(k)) ++r.uncovered[t];
  }
  r.saved_unix_ms = NowMs();
  return s;
}

absl::Status ExecutionManager::Save(Session& s, const std::vector<v1::ExecutionEvent>* answer) {
  v1::ExecutionSessionState st;
  st.set_session_id(s.id);
  st.set_job(s.job);
  st.set_robot(s.robot);
  st.set_last_sequence(s.last_sequence);
  SetVec(st.mutable_pose(), s.pose);
  st.set_have_pose(s.have_pose);
  st.set_announced(s.announced);
  st.set_done(s.done);
  for (uint32_t t = 0; t < s.recorded_target.size(); ++t) {
    if (s.recorded_target[t]) st.add_recorded_targets(t);
  }
  for (int k = 0; k < static_cast<int>(s.confirmed.size()); ++k) {
    if (s.confirmed[k]) st.add_confirmed_waypoints(k);
  }
  *st.mutable_monitor() = s.monitor->State();
  if (answer != nullptr) {
    s.last_answer.clear();
    for (const auto& e : *answer) s.last_answer.push_back(e.SerializeAsString());
  }
  for (const auto& a : s.last_answer) st.add_last_answer(a);
  s.saved_unix_ms = NowMs();
  st.set_updated_unix_ms(s.saved_unix_ms);
  return store_->PutSession(st);
}

absl::StatusOr<std::vector<v1::ExecutionEvent>> ExecutionManager::Handle(const std::string& id,
                                                                         const v1::RobotUpdate& u) {
  const Eigen::Vector3f p = ToVector3f(u.position());
  if (!p.allFinite() || !std::isfinite(u.yaw_deg()) || !std::isfinite(u.observed_radius_m())) {
    return absl::InvalidArgumentError("position, yaw_deg and observed_radius_m must be finite");
  }
  if (u.obstacle_points_size() > kMaxObstaclePointsPerUpdate) {
    return absl::InvalidArgumentError(
        absl::StrFormat("an update carries at most %d obstacle_points (got %d)",
                        kMaxObstaclePointsPerUpdate, u.obstacle_points_size()));
  }
  for (const auto& q : u.obstacle_points()) {
    if (!ToVector3f(q).allFinite())
      return absl::InvalidArgumentError("obstacle_points must be finite");
  }
  std::shared_ptr<Session> s;
  std::unique_lock<std::mutex> lock;
  // Evicted (done or idle) before or while this update waited for it: resumed from the job
  // store, where it was saved; the evicted copy would lose the update.
  for (;;) {
    auto found = Find(id);
    if (!found.ok()) return found.status();
    s = *std::move(found);
    lock = std::unique_lock<std::mutex>(s->mu);
    if (!s->evicted) break;
    lock.unlock();
  }
  if (u.event() == v1::RobotUpdate::DATA_RECORDED &&
      (u.recorded_waypoint() < 0 || u.recorded_waypoint() >= s->view->plan.viewpoints_size())) {
    return absl::InvalidArgumentError(
        absl::StrFormat("recorded_waypoint %d is not a waypoint of this plan (0..%d)",
                        u.recorded_waypoint(), s->view->plan.viewpoints_size() - 1));
  }
  s->active_unix_ms = NowMs();
  std::vector<v1::ExecutionEvent> out;
  RouteMonitor& m = *s->monitor;
  auto event = [&](v1::ExecutionEvent::Kind kind) -> v1::ExecutionEvent& {
    out.emplace_back();
    v1::ExecutionEvent& e = out.back();
    e.set_kind(kind);
    e.set_session_id(s->id);
    e.set_ack_sequence(u.sequence());
    return e;
  };
  auto next_path = [&](v1::ExecutionEvent& e) {
    e.set_waypoint(m.next_waypoint());
    if (m.next_waypoint() >= m.waypoint_count()) return;
    // From where the robot is, along the route, to the next stop.
    const size_t to = m.waypoint_route_index()[m.next_waypoint()];
    if (s->have_pose) SetVec(e.add_path(), s->pose);
    for (size_t i = m.progress_index() + (s->have_pose ? 1 : 0); i <= to && i < m.route().size();
         ++i) {
      SetVec(e.add_path(), m.route()[i]);
    }
    if (e.path_size() == 1 && to < m.route().size()) SetVec(e.add_path(), m.route()[to]);
  };
  if (!s->announced) {
    s->announced = true;
    event(v1::ExecutionEvent::SESSION);
    if (m.next_waypoint() < m.waypoint_count()) next_path(event(v1::ExecutionEvent::NEXT_WAYPOINT));
  }
  if (u.sequence() == s->last_sequence && !s->last_answer.empty() && out.empty()) {
    // The last update again: its answer was lost on the way, so send that answer again.
    for (const auto& bytes : s->last_answer) {
      out.emplace_back();
      out.back().ParseFromString(bytes);
    }
    return out;
  }
  if (u.sequence() <= s->last_sequence) {  // an older resent update: already applied
    auto& ack = event(v1::ExecutionEvent::PROGRESS);
    ack.set_waypoints_done(static_cast<uint32_t>(m.handled_count()));
    ack.set_waypoints_total(static_cast<uint32_t>(m.waypoint_count()));
    ack.set_distance_left_m(m.distance_left_m());
    ack.set_waypoint(m.next_waypoint());
    return out;
  }
  s->last_sequence = u.sequence();
  RobotReport report;
  if (u.has_position()) {
    s->pose = p;
    s->have_pose = true;
    report.position = p;
  }
  for (const auto& q : u.obstacle_points()) report.obstacle_points.push_back(ToVector3f(q));
  report.observed_radius_m = static_cast<float>(std::max(0.0, u.observed_radius_m()));
  report.stuck = u.event() == v1::RobotUpdate::STUCK;
  report.time_s =
      1e-3 * static_cast<double>(u.timestamp_unix_ms() > 0 ? u.timestamp_unix_ms() : NowMs());
  const bool obstacles = !report.obstacle_points.empty();
  const std::vector<MonitorEvent> events = m.Apply(report);
  if (u.event() == v1::RobotUpdate::DATA_RECORDED && !s->confirmed[u.recorded_waypoint()]) {
    s->confirmed[u.recorded_waypoint()] = 1;
    ++s->confirmed_count;
  }
  const PlanVisibility& vis = *s->view->visibility;
  // Where the sensor of stop k is: the plan's pose, carried along when the stop moved.
  auto sensor_position = [&](int k) -> Eigen::Vector3f {
    const auto& vp = s->view->plan.viewpoints(k);
    if (!m.moved()[k]) return ToVector3f(vp.position());
    return ToVector3f(vp.position()) + m.route()[m.waypoint_route_index()[k]] -
           ToVector3f(vp.base_position());
  };
  for (const auto& e : events) {
    switch (e.kind) {
      case MonitorEvent::kRecord: {
        auto& r = event(v1::ExecutionEvent::RECORD);
        r.set_waypoint(e.waypoint);
        for (uint32_t t : vis.visible(e.waypoint)) {
          if (!s->recorded_target[t]) {
            s->recorded_target[t] = true;
            ++s->recorded;
          }
        }
        SetVec(r.mutable_sensor_position(), sensor_position(e.waypoint));
        *r.mutable_sensor_orientation() = s->view->plan.viewpoints(e.waypoint).orientation();
        if (m.next_waypoint() < m.waypoint_count()) {
          next_path(event(v1::ExecutionEvent::NEXT_WAYPOINT));
        }
        break;
      }
      case MonitorEvent::kReplanned: {
        auto& r = event(v1::ExecutionEvent::REPLANNED);
        r.set_reason(e.reason);
        next_path(r);
        break;
      }
      case MonitorEvent::kMoved: {
        auto& r = event(v1::ExecutionEvent::WAYPOINT_MOVED);
        r.set_waypoint(e.waypoint);
        r.set_reason(e.reason);
        SetVec(r.mutable_sensor_position(), sensor_position(e.waypoint));
        *r.mutable_sensor_orientation() = s->view->plan.viewpoints(e.waypoint).orientation();
        break;
      }
      case MonitorEvent::kSkipped: {
        auto& r = event(v1::ExecutionEvent::WAYPOINT_SKIPPED);
        r.set_waypoint(e.waypoint);
        r.set_reason(e.reason);
        uint32_t lost = 0;
        for (uint32_t t : vis.visible(e.waypoint)) {
          if (vis.cover_count(t) == ++s->uncovered[t] && !s->recorded_target[t]) ++lost;
        }
        r.set_lost_target_count(lost);
        break;
      }
      case MonitorEvent::kDone:
        s->done = true;
        event(v1::ExecutionEvent::DONE).set_reason(e.reason);
        Log(LogLevel::kInfo,
            absl::StrFormat("execution session %s DONE: %d of %d waypoints recorded", s->id,
                            static_cast<int>(std::count(s->monitor->skipped().begin(),
                                                        s->monitor->skipped().end(), 0)),
                            m.waypoint_count()),
            "", s->job);
        break;
    }
  }
  auto& progress = event(v1::ExecutionEvent::PROGRESS);
  progress.set_waypoints_done(static_cast<uint32_t>(m.handled_count()));
  progress.set_waypoints_total(static_cast<uint32_t>(m.waypoint_count()));
  progress.set_distance_left_m(m.distance_left_m());
  progress.set_waypoint(m.next_waypoint());
  progress.set_coverage_recorded(
      vis.covered() == 0 ? 0.0 : static_cast<double>(s->recorded) / vis.covered());
  progress.set_waypoints_confirmed(static_cast<uint32_t>(s->confirmed_count));
  // Saved when the robot's task changed; a pose-only update at most once a second.
  if (!events.empty() || obstacles || u.event() != v1::RobotUpdate::EVENT_UNSPECIFIED ||
      u.sequence() == 1 || NowMs() - s->saved_unix_ms >= 1000) {
    if (auto st = Save(*s, &out); !st.ok()) {
      progress.set_reason("session state not saved: " + std::string(st.message()));
      s->last_answer.back() = progress.SerializeAsString();
    } else if (s->done) {
      // Saved with its DONE answer: out of memory (a resent update resumes it from the store).
      Drop(*s);
    }
  } else {
    s->last_answer.clear();
    for (const auto& e : out) s->last_answer.push_back(e.SerializeAsString());
  }
  return out;
}

}  // namespace covplan::server
