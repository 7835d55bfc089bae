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

std::vector<ExecutionManager::LiveSession> ExecutionManager::LiveSessions(const std::string& job) {
  std::vector<std::shared_ptr<Session>> of_job;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& [id, s] : sessions_) {
      if (s->job == job) of_job.push_back(s);  // id and job are set before a session is listed
    }
  }
  std::vector<LiveSession> out;
  for (const auto& s : of_job) {  // a session's mu after mu_ is released: the lock order holds
    std::lock_guard<std::mutex> lock(s->mu);
    if (s->evicted || s->run == nullptr) continue;
    LiveSession l;
    l.id = s->id;
    l.robot = s->robot;
    l.position = s->run->pose();
    l.done = s->run->done();
    l.progress = s->run->Progress();
    l.active_unix_ms = s->active_unix_ms;
    out.push_back(std::move(l));
  }
  return out;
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
  s->run = std::make_unique<ExecutionSession>(
      s->view->layers, std::shared_ptr<const v1::Plan>(s->view, &s->view->plan),
      s->view->visibility, o);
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
  if (auto st = r.run->Restore(*saved); !st.ok()) return st;
  r.id = saved->session_id();
  r.robot = saved->robot();
  r.last_sequence = saved->last_sequence();
  r.announced = saved->announced();
  r.last_answer.assign(saved->last_answer().begin(), saved->last_answer().end());
  r.saved_unix_ms = NowMs();
  return s;
}

absl::Status ExecutionManager::Save(Session& s, const std::vector<v1::ExecutionEvent>* answer) {
  v1::ExecutionSessionState st;
  st.set_session_id(s.id);
  st.set_job(s.job);
  st.set_robot(s.robot);
  st.set_last_sequence(s.last_sequence);
  st.set_announced(s.announced);
  s.run->SaveTo(st);
  if (answer != nullptr) {
    s.last_answer.clear();
    for (const auto& e : *answer) s.last_answer.push_back(e.SerializeAsString());
  }
  for (const auto& a : s.last_answer) st.add_last_answer(a);
  s.saved_unix_ms = NowMs();
  st.set_updated_unix_ms(s.saved_unix_ms);
  return store_->PutSession(st);
}

v1::ExecutionEvent ExecutionManager::ToProto(const SessionEvent& e) {
  v1::ExecutionEvent out;
  switch (e.kind) {
    case SessionEvent::kNextWaypoint:
      out.set_kind(v1::ExecutionEvent::NEXT_WAYPOINT);
      break;
    case SessionEvent::kRecord:
      out.set_kind(v1::ExecutionEvent::RECORD);
      break;
    case SessionEvent::kReplanned:
      out.set_kind(v1::ExecutionEvent::REPLANNED);
      break;
    case SessionEvent::kMoved:
      out.set_kind(v1::ExecutionEvent::WAYPOINT_MOVED);
      break;
    case SessionEvent::kSkipped:
      out.set_kind(v1::ExecutionEvent::WAYPOINT_SKIPPED);
      out.set_lost_target_count(e.lost_target_count);
      break;
    case SessionEvent::kDone:
      out.set_kind(v1::ExecutionEvent::DONE);
      break;
  }
  if (e.kind != SessionEvent::kDone) out.set_waypoint(e.waypoint);
  if (!e.reason.empty()) out.set_reason(e.reason);
  for (const auto& p : e.path) SetVec(out.add_path(), p);
  if (e.kind == SessionEvent::kRecord || e.kind == SessionEvent::kMoved) {
    SetVec(out.mutable_sensor_position(), e.sensor_position);
    *out.mutable_sensor_orientation() = e.sensor_orientation;
  }
  return out;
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
  RobotReport report;
  if (u.has_position()) report.position = p;
  for (const auto& q : u.obstacle_points()) report.obstacle_points.push_back(ToVector3f(q));
  report.observed_radius_m = static_cast<float>(std::max(0.0, u.observed_radius_m()));
  report.stuck = u.event() == v1::RobotUpdate::STUCK;
  report.time_s =
      1e-3 * static_cast<double>(u.timestamp_unix_ms() > 0 ? u.timestamp_unix_ms() : NowMs());
  std::optional<int> confirmed;
  if (u.event() == v1::RobotUpdate::DATA_RECORDED) confirmed = u.recorded_waypoint();

  std::shared_ptr<Session> s;
  std::unique_lock<std::mutex> lock;
  // Evicted (done or idle) before or while this update waited for it: resumed from the job
  // store, where it was saved; the evicted copy would lose the update.
  bool reloaded = false;
  for (;;) {
    auto found = Find(id);
    if (!found.ok()) return found.status();
    s = *std::move(found);
    lock = std::unique_lock<std::mutex>(s->mu);
    if (s->evicted) {
      lock.unlock();
      continue;
    }
    // Updates skipped since this copy's last (robots may skip numbers: asked of the store): if
    // the stored session is newer, they went to another replica, which saved them; this copy is
    // older and resumes from the store. Once per update.
    if (limits_.shared_store && !reloaded && u.sequence() > s->last_sequence + 1) {
      reloaded = true;
      auto stored = store_->GetSession(id);
      if (stored.ok() && stored->last_sequence() > s->last_sequence) {
        Drop(*s);
        lock.unlock();
        continue;
      }
    }
    break;
  }
  if (auto st = s->run->Check(report, confirmed); !st.ok()) return st;
  s->active_unix_ms = NowMs();
  std::vector<v1::ExecutionEvent> out;
  auto add = [&](v1::ExecutionEvent e) -> v1::ExecutionEvent& {
    e.set_session_id(s->id);
    e.set_ack_sequence(u.sequence());
    out.push_back(std::move(e));
    return out.back();
  };
  // The PROGRESS event; `with_coverage` for an update that was applied.
  auto progress = [&](bool with_coverage) -> v1::ExecutionEvent& {
    const SessionProgress p = s->run->Progress();
    v1::ExecutionEvent e;
    e.set_kind(v1::ExecutionEvent::PROGRESS);
    e.set_waypoints_done(static_cast<uint32_t>(p.waypoints_done));
    e.set_waypoints_total(static_cast<uint32_t>(p.waypoints_total));
    e.set_distance_left_m(p.distance_left_m);
    e.set_waypoint(p.next_waypoint);
    if (with_coverage) {
      e.set_coverage_recorded(p.coverage_recorded);
      e.set_waypoints_confirmed(static_cast<uint32_t>(p.waypoints_confirmed));
    }
    return add(std::move(e));
  };
  if (!s->announced) {
    s->announced = true;
    v1::ExecutionEvent session;
    session.set_kind(v1::ExecutionEvent::SESSION);
    add(std::move(session));
    if (s->run->monitor().next_waypoint() < s->run->waypoint_count()) {
      add(ToProto(s->run->NextWaypoint()));
    }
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
    progress(/*with_coverage=*/false);
    return out;
  }
  s->last_sequence = u.sequence();
  auto events = s->run->Apply(report, confirmed);
  if (!events.ok()) return events.status();  // not reached: Check passed above
  for (const auto& e : *events) {
    add(ToProto(e));
    if (e.kind == SessionEvent::kDone) {
      Log(LogLevel::kInfo,
          absl::StrFormat("execution session %s DONE: %d of %d waypoints recorded", s->id,
                          s->run->recorded_waypoint_count(), s->run->waypoint_count()),
          "", s->job);
    }
  }
  progress(/*with_coverage=*/true);
  // Saved when the robot's task changed; a pose-only update at most once a second.
  if (!events->empty() || !report.obstacle_points.empty() ||
      u.event() != v1::RobotUpdate::EVENT_UNSPECIFIED || u.sequence() == 1 ||
      NowMs() - s->saved_unix_ms >= 1000) {
    if (auto st = Save(*s, &out); !st.ok()) {
      out.back().set_reason("session state not saved: " + std::string(st.message()));
      s->last_answer.back() = out.back().SerializeAsString();
    } else if (s->run->done()) {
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
