// Execution monitoring over loopback: the real server, the real robot session library.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <numeric>
#include <thread>

#include "client/robot/path_follower.h"
#include "client/robot/robot_session.h"
#include "core/execution/obstacle_truth.h"
#include "core/util/vec3_proto.h"
#include "covplan/v1/service.grpc.pb.h"
#include "tests/support/sample_plan.h"
#include "tests/support/server_process.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

using robot::RobotSession;

// A planned job on the artificial building, ready to drive.
std::string PlannedJob(remote::RemoteClient& client) {
  auto planned = PlanSampleBuilding(client, "fleet");
  EXPECT_TRUE(planned.ok()) << planned.status();
  return planned.ok() ? planned->job : "";
}

// Checks the event protocol of one answer: at most one REPLANNED, no waypoint out of range.
void ExpectCleanAnswer(const std::vector<v1::ExecutionEvent>& answer, int waypoints) {
  int replanned = 0;
  for (const auto& e : answer) {
    replanned += e.kind() == v1::ExecutionEvent::REPLANNED;
    if (e.kind() == v1::ExecutionEvent::NEXT_WAYPOINT || e.kind() == v1::ExecutionEvent::RECORD) {
      EXPECT_GE(e.waypoint(), 0);
      EXPECT_LT(e.waypoint(), waypoints);
    }
  }
  EXPECT_LE(replanned, 1);
}

// A simulated robot: drives 0.2 m per update along the latest path from the server.
struct Driver {
  explicit Driver(RobotSession& s) : session(s) {}
  RobotSession& session;
  robot::PathFollower motion;
  bool done = false;
  std::vector<v1::ExecutionEvent> events;

  // Boxes the robot's lidar sees within 4 m, each point reported once.
  std::vector<Eigen::Vector3f> boxes;
  std::vector<char> reported;
  int waypoints = 1 << 30;

  void Step(std::vector<Eigen::Vector3f> obstacles = {}) {
    reported.resize(boxes.size(), 0);
    for (size_t i = 0; i < boxes.size(); ++i) {
      const Eigen::Vector3f at(motion.pose().x(), motion.pose().y(), motion.pose().z());
      if (!reported[i] && motion.have_pose() && (boxes[i] - at).head<2>().norm() < 4.0f) {
        obstacles.push_back(boxes[i]);
        reported[i] = 1;
      }
    }
    v1::RobotUpdate u;
    if (motion.have_pose()) *u.mutable_position() = motion.pose();
    for (const auto& o : obstacles) {
      auto* p = u.add_obstacle_points();
      p->set_x(o.x());
      p->set_y(o.y());
      p->set_z(o.z());
    }
    auto answer = session.Send(u);
    ASSERT_TRUE(answer.ok()) << answer.status();
    ExpectCleanAnswer(*answer, waypoints);
    for (const auto& e : *answer) {
      events.push_back(e);
      motion.Take(e);
      done |= e.kind() == v1::ExecutionEvent::DONE;
    }
    motion.Advance(0.2);
  }
  int Count(v1::ExecutionEvent::Kind kind) const {
    return static_cast<int>(std::count_if(events.begin(), events.end(),
                                          [&](const auto& e) { return e.kind() == kind; }));
  }
  std::vector<int> Recorded() const {
    std::vector<int> r;
    for (const auto& e : events) {
      if (e.kind() == v1::ExecutionEvent::RECORD) r.push_back(e.waypoint());
    }
    return r;
  }
};

// The points a lidar sees of a box size_m wide and 0.8 m high standing on the floor at `c`.
std::vector<Eigen::Vector3f> BoxSides(const Eigen::Vector3f& c, float size_m) {
  const Eigen::Vector3f half(0.5f * size_m, 0.5f * size_m, 0);
  return covplan::BoxSides({c - half, c + half + Eigen::Vector3f(0, 0, 0.8f)});
}

// A planned job on the artificial building and its plan, on a fresh server.
struct Mission {
  explicit Mission(const std::string& dir)
      : server(testing_util::FreshDir(dir)), client(server.address()) {
    job = PlannedJob(client);
    auto p = client.GetPlan(job);
    EXPECT_TRUE(p.ok()) << p.status();
    if (p.ok()) plan = *std::move(p);
  }
  Server server;
  remote::RemoteClient client;
  std::string job;
  v1::Plan plan;
};

// The route point `metres` along the plan's route.
Eigen::Vector3f AlongRoute(const v1::Plan& plan, double metres) {
  double d = 0;
  for (int i = 1; i < plan.route_size(); ++i) {
    const Eigen::Vector3f a = ToVector3f(plan.route(i - 1)), b = ToVector3f(plan.route(i));
    if (d + (b - a).norm() >= metres)
      return a + (b - a).normalized() * static_cast<float>(metres - d);
    d += (b - a).norm();
  }
  return ToVector3f(plan.route(plan.route_size() - 1));
}

// 0, 1, ... : what a robot records when it drives the whole plan.
std::vector<int> EveryWaypointInOrder(const v1::Plan& plan) {
  std::vector<int> all(plan.viewpoints_size());
  std::iota(all.begin(), all.end(), 0);
  return all;
}

// How often the server's log has `words`.
int TimesLogged(const std::string& log, const std::string& words) {
  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  int n = 0;
  for (size_t at = text.find(words); at != std::string::npos; at = text.find(words, at + 1)) ++n;
  return n;
}

TEST(Execution, CleanRunWithAWifiDropRecordsEveryViewpointOnce) {
  Server server(testing_util::FreshDir("exec_clean"));
  remote::RemoteClient client(server.address());
  const std::string job = PlannedJob(client);
  const auto plan = client.GetPlan(job);
  ASSERT_TRUE(plan.ok());
  RobotSession session(server.address(), job);
  Driver d(session);
  for (int i = 0; i < 5000 && !d.done; ++i) {
    if (i == 40) session.Disconnect();  // Wi-Fi gone; the next update reconnects and resumes
    d.Step();
  }
  EXPECT_TRUE(d.done);
  const std::vector<int> expected = EveryWaypointInOrder(*plan);
  EXPECT_EQ(d.Recorded(), expected) << "every waypoint once, in order";
  EXPECT_FALSE(session.session_id().empty());
  // All the plan's coverage was recorded.
  double coverage = 0;
  for (const auto& e : d.events) {
    if (e.kind() == v1::ExecutionEvent::PROGRESS) coverage = e.coverage_recorded();
  }
  EXPECT_NEAR(coverage, 1.0, 1e-9);
  // RECORD says where the sensor should be.
  for (const auto& e : d.events) {
    if (e.kind() != v1::ExecutionEvent::RECORD) continue;
    EXPECT_NEAR(e.sensor_position().z(), plan->viewpoints(e.waypoint()).position().z(), 1e-6);
  }
}

// Sessions leave memory when idle (here with an idle time of 0: at the next session opened)
// and when DONE; an update with their id resumes them from the job store, where they were
// saved, and the mission goes on as if they had stayed.
TEST(Execution, IdleAndDoneSessionsLeaveMemoryAndResume) {
  const std::string dir = testing_util::FreshDir("exec_evict");
  const std::string log = dir + "/server.log";
  Server server(dir + "/data", {"--session-idle-seconds", "0"}, log);
  remote::RemoteClient client(server.address());
  const std::string job = PlannedJob(client);
  const auto plan = client.GetPlan(job);
  ASSERT_TRUE(plan.ok());
  RobotSession a(server.address(), job);
  Driver da(a);
  for (int i = 0; i < 30; ++i) da.Step();
  RobotSession b(server.address(), job);  // opening a session evicts the idle ones
  Driver db(b);
  db.Step();
  for (int i = 0; i < 5000 && !da.done; ++i) da.Step();
  ASSERT_TRUE(da.done);
  const std::vector<int> expected = EveryWaypointInOrder(*plan);
  EXPECT_EQ(da.Recorded(), expected) << "every waypoint once, in order, across the eviction";
  // DONE: out of memory too; one more update resumes it, and it is still done.
  v1::RobotUpdate after;
  *after.mutable_position() = da.motion.pose();
  auto answer = a.Send(after);
  ASSERT_TRUE(answer.ok()) << answer.status();
  ASSERT_FALSE(answer->empty());
  EXPECT_EQ(answer->back().waypoints_done(), static_cast<uint32_t>(plan->viewpoints_size()));
  // With an idle time of 0, opening a session evicts every session not busy, itself included.
  EXPECT_EQ(TimesLogged(log, a.session_id() + " resumed"), 3)
      << "resumed after its own opening, after b's, and after DONE";
}

// With no idle time, every session opened evicts every other one that is not busy: a robot
// driving while other robots open sessions is evicted and resumed between (and while waiting
// for) its updates, and still records every waypoint once, in order, with no update lost.
TEST(Execution, SessionEvictedWhileItsRobotDrivesLosesNothing) {
  const std::string dir = testing_util::FreshDir("exec_evict_race");
  const std::string log = dir + "/server.log";
  Server server(dir + "/data", {"--session-idle-seconds", "0"}, log);
  remote::RemoteClient client(server.address());
  const std::string job = PlannedJob(client);
  const auto plan = client.GetPlan(job);
  ASSERT_TRUE(plan.ok());
  std::atomic<bool> driving{true};
  std::atomic<int> opened{0};
  std::thread others([&] {
    while (driving.load()) {
      RobotSession c(server.address(), job);
      Driver dc(c);
      dc.Step();
      ++opened;
    }
  });
  RobotSession a(server.address(), job);
  Driver da(a);
  int waits = 0;
  for (int i = 0; i < 5000 && !da.done; ++i) {
    // Now and then two other sessions open between two updates: the second began opening
    // after the first was counted, so while this robot's session was idle, and evicted it.
    if (i % 20 == 10) {
      const int seen = opened.load();
      for (int ms = 0; ms < 30000 && opened.load() < seen + 2; ++ms) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      ++waits;
    }
    da.Step();
  }
  driving = false;
  others.join();
  ASSERT_TRUE(da.done);
  const std::vector<int> expected = EveryWaypointInOrder(*plan);
  EXPECT_EQ(da.Recorded(), expected) << "every waypoint once, in order";
  EXPECT_GE(TimesLogged(log, a.session_id() + " resumed"), waits)
      << "evicted at least once per wait, resumed on the next update";
  EXPECT_GT(waits, 3);
}

// A fleet starting one plan at once: what each viewpoint sees is computed by the first session
// and shared, not once per robot (each would take the view's whole time, and its memory).
TEST(Execution, RobotsStartingTogetherShareOneView) {
  const std::string dir = testing_util::FreshDir("exec_start_together");
  const std::string log = dir + "/server.log";
  Server server(dir + "/data", {}, log);
  remote::RemoteClient client(server.address());
  const std::string job = PlannedJob(client);
  std::vector<std::thread> robots;
  std::atomic<int> answered{0};
  for (int r = 0; r < 4; ++r) {
    robots.emplace_back([&] {
      RobotSession session(server.address(), job);
      Driver d(session);
      d.Step();
      answered += !d.events.empty();
    });
  }
  for (auto& r : robots) r.join();
  EXPECT_EQ(answered.load(), 4);
  EXPECT_EQ(TimesLogged(log, "execution view computed"), 1);
}

TEST(Execution, TwoRobotsOnTwoPlansAtOnce) {
  Server server(testing_util::FreshDir("exec_two"));
  remote::RemoteClient client(server.address());
  const std::string job_a = PlannedJob(client), job_b = PlannedJob(client);
  RobotSession a(server.address(), job_a), b(server.address(), job_b);
  Driver da(a), db(b);
  for (int i = 0; i < 5000 && !(da.done && db.done); ++i) {
    if (!da.done) da.Step();
    if (!db.done) db.Step();
  }
  EXPECT_TRUE(da.done && db.done);
  EXPECT_NE(a.session_id(), b.session_id());
  EXPECT_EQ(da.Recorded(), db.Recorded());  // the same plan twice, driven independently
}

TEST(Execution, ObstacleAheadIsReplannedAndMalformedUpdatesAreAnswered) {
  Server server(testing_util::FreshDir("exec_obstacle"));
  remote::RemoteClient client(server.address());
  const std::string job = PlannedJob(client);
  RobotSession session(server.address(), job);
  Driver d(session);
  d.Step();
  // A malformed update: answered with a rejection, the session goes on.
  v1::RobotUpdate bad;
  bad.mutable_position()->set_x(std::nan(""));
  auto answer = session.Send(bad);
  ASSERT_TRUE(answer.ok()) << answer.status();
  ASSERT_FALSE(answer->empty());
  EXPECT_NE(answer->back().reason().find("rejected"), std::string::npos);
  // A pallet across the path 1.5 m ahead.
  for (int i = 0; i < 3; ++i) d.Step();
  const auto& path = d.motion.path();
  ASSERT_GE(path.size(), 2u);
  Eigen::Vector3f ahead(path.back().x(), path.back().y(), path.back().z());
  double travelled = 0;
  for (size_t i = d.motion.along(); i + 1 < path.size(); ++i) {
    const Eigen::Vector3f a(path[i].x(), path[i].y(), path[i].z()),
        b(path[i + 1].x(), path[i + 1].y(), path[i + 1].z());
    if (travelled + (b - a).norm() >= 1.5) {
      ahead = a + (b - a).normalized() * static_cast<float>(1.5 - travelled);
      break;
    }
    travelled += (b - a).norm();
  }
  std::vector<Eigen::Vector3f> pallet;
  for (float t = -0.3f; t <= 0.3f; t += 0.1f) pallet.push_back(ahead + Eigen::Vector3f(t, t, 0.4f));
  d.Step(pallet);
  bool replanned_or_skipped = false;
  for (const auto& e : d.events) {
    replanned_or_skipped |= e.kind() == v1::ExecutionEvent::REPLANNED ||
                            e.kind() == v1::ExecutionEvent::WAYPOINT_SKIPPED;
  }
  EXPECT_TRUE(replanned_or_skipped);
  for (int i = 0; i < 5000 && !d.done; ++i) d.Step();
  EXPECT_TRUE(d.done) << "the rest of the mission completes";
  // An unknown session is refused.
  RobotSession stranger(server.address(), "projects/fleet/jobs/none");
  EXPECT_FALSE(stranger.Send(v1::RobotUpdate()).ok());
}

// The robot reports STUCK (blocked by something it cannot report as points): the way just
// ahead is taken as blocked and replanned around, or the stop skipped; the mission completes.
// DATA_RECORDED confirmations are counted; one naming no waypoint is rejected.
TEST(Execution, StuckRobotIsReplannedAroundAndConfirmationsCount) {
  Server server(testing_util::FreshDir("exec_stuck"));
  remote::RemoteClient client(server.address());
  const std::string job = PlannedJob(client);
  RobotSession session(server.address(), job);
  Driver d(session);
  for (int i = 0; i < 5; ++i) d.Step();
  v1::RobotUpdate stuck;
  *stuck.mutable_position() = d.motion.pose();
  stuck.set_event(v1::RobotUpdate::STUCK);
  auto answer = session.Send(stuck);
  ASSERT_TRUE(answer.ok()) << answer.status();
  bool handled = false;
  for (const auto& e : *answer) {
    d.motion.Take(e);
    handled |= e.kind() == v1::ExecutionEvent::REPLANNED ||
               e.kind() == v1::ExecutionEvent::WAYPOINT_SKIPPED;
  }
  EXPECT_TRUE(handled) << "STUCK changes the way ahead";
  v1::RobotUpdate bad;
  bad.set_event(v1::RobotUpdate::DATA_RECORDED);
  bad.set_recorded_waypoint(10000);
  answer = session.Send(bad);
  ASSERT_TRUE(answer.ok());
  EXPECT_NE(answer->back().reason().find("recorded_waypoint"), std::string::npos);
  int recorded = 0;
  uint32_t confirmed = 0;
  for (int i = 0; i < 5000 && !d.done; ++i) {
    const size_t seen = d.events.size();
    d.Step();
    for (size_t j = seen; j < d.events.size(); ++j) {
      if (d.events[j].kind() != v1::ExecutionEvent::RECORD) continue;
      ++recorded;
      v1::RobotUpdate ok;
      ok.set_event(v1::RobotUpdate::DATA_RECORDED);
      ok.set_recorded_waypoint(d.events[j].waypoint());
      auto a = session.Send(ok);
      ASSERT_TRUE(a.ok());
      confirmed = a->back().waypoints_confirmed();
    }
  }
  EXPECT_TRUE(d.done);
  EXPECT_GT(recorded, 0);
  EXPECT_EQ(confirmed, static_cast<uint32_t>(recorded));
}

// kill -9 of the server mid-mission: the robot gets no answer, reconnects with backoff to the
// restarted server, and the session resumes from the job store with its obstacles and replanned
// route: every waypoint recorded once, in order, all of the plan's coverage.
TEST(Execution, SessionSurvivesAServerKill) {
  Server server(testing_util::FreshDir("exec_kill"));
  remote::RemoteClient client(server.address());
  const std::string job = PlannedJob(client);
  const auto plan = client.GetPlan(job);
  ASSERT_TRUE(plan.ok());
  ASSERT_GE(plan->viewpoints_size(), 3);
  RobotSession session(server.address(), job, /*max_retries=*/12);
  Driver d(session);
  while (d.Recorded().size() < 2 && d.events.size() < 20000) d.Step();
  ASSERT_EQ(d.Recorded().size(), 2u);
  for (int i = 0; i < 5; ++i) d.Step();  // a few pose-only updates, maybe not saved yet
  const std::string id = session.session_id();
  server.Stop(SIGKILL);
  server.Start();
  for (int i = 0; i < 5000 && !d.done; ++i) d.Step();
  EXPECT_TRUE(d.done);
  EXPECT_EQ(session.session_id(), id) << "the same session, resumed";
  const std::vector<int> expected = EveryWaypointInOrder(*plan);
  EXPECT_EQ(d.Recorded(), expected) << "every waypoint once, in order, across the restart";
  double coverage = 0;
  for (const auto& e : d.events) {
    if (e.kind() == v1::ExecutionEvent::PROGRESS) coverage = e.coverage_recorded();
  }
  EXPECT_NEAR(coverage, 1.0, 1e-9);
}

// The answer to an update is lost (the connection broke after the server applied it): the
// robot sends the same update again on a new stream and gets the same answer, RECORD included;
// an older update is only acknowledged.
TEST(Execution, ResentUpdateGetsItsAnswerAgain) {
  Server server(testing_util::FreshDir("exec_resend"));
  remote::RemoteClient client(server.address());
  const std::string job = PlannedJob(client);
  const auto plan = client.GetPlan(job);
  ASSERT_TRUE(plan.ok());
  auto channel = grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials());
  auto stub = v1::ExecutionService::NewStub(channel);
  auto exchange = [&](const v1::RobotUpdate& u) {
    grpc::ClientContext ctx;
    auto stream = stub->Execute(&ctx);
    EXPECT_TRUE(stream->Write(u));
    std::vector<v1::ExecutionEvent> answer;
    v1::ExecutionEvent e;
    while (stream->Read(&e)) {
      answer.push_back(e);
      if (e.kind() == v1::ExecutionEvent::PROGRESS && e.ack_sequence() == u.sequence()) break;
    }
    ctx.TryCancel();
    stream->Finish();
    return answer;
  };
  v1::RobotUpdate first;
  first.set_job(job);
  first.set_sequence(1);
  *first.mutable_position() = plan->route(0);
  const auto a1 = exchange(first);
  ASSERT_FALSE(a1.empty());
  ASSERT_EQ(a1.front().kind(), v1::ExecutionEvent::SESSION);
  // At the first viewpoint's stop.
  v1::RobotUpdate at_stop;
  at_stop.set_session_id(a1.front().session_id());
  at_stop.set_sequence(2);
  *at_stop.mutable_position() = plan->viewpoints(0).base_position();
  const auto a2 = exchange(at_stop);
  const auto again = exchange(at_stop);
  ASSERT_EQ(again.size(), a2.size());
  for (size_t i = 0; i < a2.size(); ++i) {
    EXPECT_EQ(again[i].SerializeAsString(), a2[i].SerializeAsString());
  }
  bool record = false;
  for (const auto& e : again) record |= e.kind() == v1::ExecutionEvent::RECORD;
  EXPECT_TRUE(record) << "the RECORD that was lost is not lost for the robot";
  first.set_session_id(a1.front().session_id());
  const auto old = exchange(first);
  ASSERT_EQ(old.size(), 1u);
  EXPECT_EQ(old[0].kind(), v1::ExecutionEvent::PROGRESS);
  EXPECT_EQ(old[0].waypoints_done(), 1u);
}

// A 0.3 m box on the route in the open, seen by the robot's lidar as it comes: driven around,
// nothing skipped, every stop recorded in order, one REPLANNED at most an answer.
TEST(Execution, BoxInTheOpenIsDrivenAroundAndEveryStopRecorded) {
  Mission mission("exec_box");
  const v1::Plan* plan = &mission.plan;
  ASSERT_GT(plan->viewpoints_size(), 0);
  RobotSession session(mission.server.address(), mission.job);
  Driver d(session);
  d.waypoints = plan->viewpoints_size();
  d.boxes = BoxSides(AlongRoute(*plan, 0.5 * plan->metrics().path_length_m()), 0.3f);
  for (int i = 0; i < 5000 && !d.done; ++i) d.Step();
  EXPECT_TRUE(d.done);
  EXPECT_EQ(d.Count(v1::ExecutionEvent::WAYPOINT_SKIPPED), 0);
  EXPECT_GE(d.Count(v1::ExecutionEvent::REPLANNED), 1);
  EXPECT_EQ(d.Recorded(), EveryWaypointInOrder(*plan));
}

// Walled in at the start (a ring of obstacles 1.2 m around the robot): every stop outside is
// skipped with its reason, the mission is DONE, and the session still answers after DONE: the
// same update resent gets DONE again (also from the job store, after a restart), a new one a
// PROGRESS, and DATA_RECORDED is accepted.
TEST(Execution, WalledInEveryStopIsSkippedAndTheSessionStillResumes) {
  Mission mission("exec_walled");
  const v1::Plan* plan = &mission.plan;
  ASSERT_GT(plan->viewpoints_size(), 0);
  Server& server = mission.server;
  RobotSession session(server.address(), mission.job);
  v1::RobotUpdate u;
  *u.mutable_position() = plan->route(0);
  const Eigen::Vector3f start = ToVector3f(plan->route(0));
  for (int i = 0; i < 180; ++i) {
    const double a = 2 * M_PI * i / 180;
    SetVec(u.add_obstacle_points(),
           start + Eigen::Vector3f(1.2f * std::cos(a), 1.2f * std::sin(a), 0.5f));
  }
  auto answer = session.Send(u);
  ASSERT_TRUE(answer.ok()) << answer.status();
  ExpectCleanAnswer(*answer, plan->viewpoints_size());
  int skipped = 0;
  bool done = false;
  for (const auto& e : *answer) {
    if (e.kind() == v1::ExecutionEvent::WAYPOINT_SKIPPED) {
      ++skipped;
      EXPECT_NE(e.reason().find("no way around the obstacles"), std::string::npos) << e.reason();
    }
    done |= e.kind() == v1::ExecutionEvent::DONE;
  }
  EXPECT_EQ(skipped, plan->viewpoints_size()) << "no stop lies within 1.2 m of the start";
  EXPECT_TRUE(done);
  // The same update again (its answer lost): DONE again, not an error.
  auto again = session.Resend();
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_TRUE(std::any_of(again->begin(), again->end(),
                          [](const auto& e) { return e.kind() == v1::ExecutionEvent::DONE; }));
  // After a restart, from the job store: a new pose and a confirmation are answered.
  server.Stop(SIGKILL);
  server.Start();
  v1::RobotUpdate later;
  *later.mutable_position() = plan->route(0);
  later.set_event(v1::RobotUpdate::DATA_RECORDED);
  later.set_recorded_waypoint(0);
  auto after = session.Send(later);
  ASSERT_TRUE(after.ok()) << after.status();
  ASSERT_FALSE(after->empty());
  EXPECT_EQ(after->back().kind(), v1::ExecutionEvent::PROGRESS);
  EXPECT_EQ(after->back().waypoints_done(), static_cast<uint32_t>(plan->viewpoints_size()));
}

// A replanned answer resent gets the same REPLANNED again; a kill -9 while the robot drives the
// detour resumes the session on the detour (the box is still known), and the mission records
// every stop.
TEST(Execution, KillDuringADetourResumesOnTheDetour) {
  Mission mission("exec_detour_kill");
  const v1::Plan* plan = &mission.plan;
  ASSERT_GT(plan->viewpoints_size(), 0);
  Server& server = mission.server;
  RobotSession session(server.address(), mission.job, /*max_retries=*/12);
  Driver d(session);
  d.waypoints = plan->viewpoints_size();
  const Eigen::Vector3f box = AlongRoute(*plan, 0.5 * plan->metrics().path_length_m());
  d.boxes = BoxSides(box, 0.4f);
  while (d.Count(v1::ExecutionEvent::REPLANNED) == 0 && d.events.size() < 20000 && !d.done) {
    d.Step();
  }
  ASSERT_EQ(d.Count(v1::ExecutionEvent::REPLANNED), 1);
  const v1::ExecutionEvent replanned =
      *std::find_if(d.events.rbegin(), d.events.rend(),
                    [](const auto& e) { return e.kind() == v1::ExecutionEvent::REPLANNED; });
  auto again = session.Resend();
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_TRUE(std::any_of(again->begin(), again->end(), [&](const auto& e) {
    return e.SerializeAsString() == replanned.SerializeAsString();
  })) << "the resent update gets the same REPLANNED";
  for (int i = 0; i < 3; ++i) d.Step();
  server.Stop(SIGKILL);
  server.Start();
  for (int i = 0; i < 5000 && !d.done; ++i) d.Step();
  EXPECT_TRUE(d.done);
  EXPECT_EQ(d.Count(v1::ExecutionEvent::WAYPOINT_SKIPPED), 0);
  EXPECT_EQ(d.Recorded(), EveryWaypointInOrder(*plan));
}

}  // namespace
}  // namespace covplan
