// execution_bench: 20 simulated robots streaming poses at 10 Hz to one covplan-server
// (issue 6's goal: < 5 ms median processing per update). Each robot drives the artificial
// building's plan in its own session and thread; the time from sending an update to the
// acknowledging PROGRESS is measured on the robot side (an upper bound of the server's work).
//
//   covplan_execution_bench [--robots 20] [--seconds 10]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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

}  // namespace

int main(int argc, char** argv) {
  int robots = 20;
  double seconds = 10;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--robots") robots = std::atoi(argv[++i]);
    if (std::string(argv[i]) == "--seconds") seconds = std::atof(argv[++i]);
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
