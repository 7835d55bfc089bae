// execution_bench: 20 simulated robots streaming poses at 10 Hz to one covplan-server
// (issue 6's goal: < 5 ms median processing per update). Each robot drives the artificial
// building's plan in its own session and thread; the time from sending an update to the
// acknowledging PROGRESS is measured on the robot side (an upper bound of the server's work).
//
//   covplan_execution_bench [--robots 20] [--seconds 10]
//
// With --sessions N it measures the memory a session costs instead: N robots each open a
// session with one update and stay connected; the server's resident memory (VmRSS) before and
// after, per session.
//
//   covplan_execution_bench --sessions 2000
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <mutex>
#include <thread>

#include "bench/bench_server.h"
#include "client/remote/remote_client.h"
#include "client/robot/path_follower.h"
#include "client/robot/robot_session.h"
#include "core/model/profile_loader.h"
#include "covplan/v1/service.pb.h"

namespace {

using Clock = std::chrono::steady_clock;

// The process's resident memory in KiB (VmRSS of /proc/<pid>/status), or -1.
long RssKib(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::atol(line.c_str() + 6);
  }
  return -1;
}

// Opens `count` sessions of `job`, one update each, from 8 threads; returns the failures.
size_t OpenSessions(const std::string& address, const std::string& job, int count,
                    std::vector<std::unique_ptr<covplan::robot::RobotSession>>& sessions) {
  std::mutex mu;
  size_t errors = 0;
  std::vector<std::thread> threads;
  std::atomic<int> next{0};
  for (int w = 0; w < 8; ++w) {
    threads.emplace_back([&] {
      for (int i; (i = next++) < count;) {
        auto session = std::make_unique<covplan::robot::RobotSession>(address, job);
        covplan::v1::RobotUpdate u;
        u.set_robot("bench-" + std::to_string(i));
        auto events = session->Send(u);
        std::lock_guard<std::mutex> lock(mu);
        if (!events.ok()) ++errors;
        sessions.push_back(std::move(session));
      }
    });
  }
  for (auto& t : threads) t.join();
  return errors;
}

}  // namespace

int main(int argc, char** argv) {
  int robots = 20, session_count = 0;
  double seconds = 10;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--robots") robots = std::atoi(argv[++i]);
    if (std::string(argv[i]) == "--seconds") seconds = std::atof(argv[++i]);
    if (std::string(argv[i]) == "--sessions") session_count = std::atoi(argv[++i]);
  }
  covplan::BenchServer server("covplan_execution_bench");
  if (!server.ready()) return 1;
  const std::string& address = server.address();
  covplan::remote::RemoteClient client(address, 600);
  auto model = client.Upload("fleet", covplan::DataDir() + "/artificial_building.obj");
  if (!model.ok() ||
      client.WaitForModel(model->name(), 600)->state() != covplan::v1::Model::READY) {
    return 1;
  }
  covplan::v1::PlanOptions options;
  auto job = client.CreatePlanJob(model->name(), options);
  if (!job.ok() ||
      client.Watch(job->name(), nullptr, 600)->state() != covplan::v1::Job::SUCCEEDED) {
    return 1;
  }
  if (session_count > 0) {
    // One session first, so the job's shared view (what each viewpoint sees) is counted
    // apart from the sessions.
    std::vector<std::unique_ptr<covplan::robot::RobotSession>> sessions;
    if (OpenSessions(address, job->name(), 1, sessions) != 0) return 1;
    const long before = RssKib(server.pid());
    const size_t errors = OpenSessions(address, job->name(), session_count, sessions);
    const long after = RssKib(server.pid());
    std::printf("covplan_execution_bench: %d sessions (%zu refused or failed)\n", session_count,
                errors);
    std::printf("  server RSS %.1f MiB -> %.1f MiB: %.1f KiB per session, %.0f sessions per GiB\n",
                before / 1024.0, after / 1024.0,
                static_cast<double>(after - before) / session_count,
                (1024.0 * 1024.0) / (static_cast<double>(after - before) / session_count));
    return 0;
  }
  std::mutex mu;
  std::vector<double> latencies_ms;
  size_t errors = 0;
  std::vector<std::thread> threads;
  for (int r = 0; r < robots; ++r) {
    threads.emplace_back([&, r] {
      covplan::robot::RobotSession session(address, job->name());
      covplan::robot::PathFollower robot;
      std::vector<double> mine;
      const auto end = Clock::now() + std::chrono::milliseconds(static_cast<int>(seconds * 1000));
      auto next = Clock::now() + std::chrono::milliseconds(r * 5);  // spread the robots
      while (Clock::now() < end) {
        std::this_thread::sleep_until(next);
        next += std::chrono::milliseconds(100);  // 10 Hz
        covplan::v1::RobotUpdate u;
        if (robot.have_pose()) *u.mutable_position() = robot.pose();
        const auto t0 = Clock::now();
        auto events = session.Send(u);
        mine.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        if (!events.ok()) {
          std::lock_guard<std::mutex> lock(mu);
          ++errors;
          break;
        }
        for (const auto& e : *events) robot.Take(e);
        robot.Advance(0.15);  // 1.5 m/s
      }
      std::lock_guard<std::mutex> lock(mu);
      latencies_ms.insert(latencies_ms.end(), mine.begin(), mine.end());
    });
  }
  for (auto& t : threads) t.join();
  std::sort(latencies_ms.begin(), latencies_ms.end());
  auto at = [&](double q) {
    return latencies_ms[static_cast<size_t>(q * (latencies_ms.size() - 1))];
  };
  std::printf("covplan_execution_bench: %d robots x 10 Hz for %.0f s: %zu updates, %zu errors\n",
              robots, seconds, latencies_ms.size(), errors);
  std::printf("  update round trip: median %.2f ms, p90 %.2f ms, p99 %.2f ms, max %.2f ms\n",
              at(0.5), at(0.9), at(0.99), latencies_ms.back());
  return errors == 0 ? 0 : 1;
}
