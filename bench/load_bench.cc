// load_bench: the service under a site's worth of load for a fixed time (issue 8), against one
// covplan-server on loopback, through the client library:
//   8 planners, each keeping one planning job in flight (create, poll until it ends, next; the
//     seed changes every job, so no two are the same request);
//   20 robots streaming poses at 10 Hz along the plan (a new session when a mission is DONE);
//   50 pollers, each calling GetJob once a second on a planner's current job;
//   a flood every 60 s: 40 jobs submitted at once, which the full queue must refuse with
//     RESOURCE_EXHAUSTED (the accepted ones are cancelled again).
// Unexpected errors (anything but the flood's and the planners' RESOURCE_EXHAUSTED) are
// counted by kind; the server's resident memory is sampled every second.
//
//   covplan_load_bench [--seconds 600] [--max-jobs 100000]
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "bench/bench_server.h"
#include "client/remote/remote_client.h"
#include "client/robot/path_follower.h"
#include "client/robot/robot_session.h"
#include "core/model/profile_loader.h"
#include "covplan/v1/service.pb.h"

namespace {

using Clock = std::chrono::steady_clock;
using covplan::v1::Job;

constexpr int kPlanners = 8, kRobots = 20, kPollers = 50, kFloodJobs = 40, kQueue = 16;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

bool Ended(Job::State s) { return s == Job::SUCCEEDED || s == Job::FAILED || s == Job::CANCELLED; }

// kB from /proc/<pid>/status ("VmRSS", "VmHWM").
long StatusKb(pid_t pid, const std::string& key) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(key + ":", 0) == 0) return std::atol(line.c_str() + key.size() + 1);
  }
  return -1;
}

// Latencies and unexpected errors, shared by every thread.
class Record {
 public:
  void Latency(const std::string& what, double ms) {
    std::lock_guard<std::mutex> lock(mu_);
    latencies_[what].push_back(ms);
  }
  void Error(const std::string& what, const absl::Status& s) {
    std::lock_guard<std::mutex> lock(mu_);
    const std::string key = what + " " + absl::StatusCodeToString(s.code());
    if (errors_[key]++ == 0)
      std::fprintf(stderr, "load_bench: %s: %s\n", key.c_str(), std::string(s.message()).c_str());
  }
  size_t ErrorCount() const {
    size_t n = 0;
    for (const auto& [k, v] : errors_) n += v;
    return n;
  }
  void Print() {
    for (auto& [what, v] : latencies_) {
      std::sort(v.begin(), v.end());
      auto at = [&](double q) { return v[static_cast<size_t>(q * (v.size() - 1))]; };
      std::printf("  %-14s %8zu calls  p50 %7.2f ms  p99 %7.2f ms  max %8.2f ms\n", what.c_str(),
                  v.size(), at(0.5), at(0.99), v.back());
    }
    std::printf("  unexpected errors: %zu\n", ErrorCount());
    for (const auto& [k, n] : errors_) std::printf("    %-40s %zu\n", k.c_str(), n);
  }

 private:
  std::mutex mu_;
  std::map<std::string, std::vector<double>> latencies_;
  std::map<std::string, size_t> errors_;
};

}  // namespace

int main(int argc, char** argv) {
  double seconds = 600;
  long max_jobs = 100000;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--seconds") seconds = std::atof(argv[++i]);
    if (std::string(argv[i]) == "--max-jobs") max_jobs = std::atol(argv[++i]);
  }
  covplan::BenchServer server("covplan_load_bench",
                              {"--workers", "2", "--queue", std::to_string(kQueue),
                               "--max-jobs-per-project", "64", "--log-format", "json"});
  if (!server.ready()) return 1;
  const std::string address = server.address();
  covplan::remote::RemoteClient admin(address, 600);
  auto model = admin.Upload("load", covplan::DataDir() + "/artificial_building.obj");
  if (!model.ok()) return 1;
  auto ready = admin.WaitForModel(model->name(), 600);
  if (!ready.ok() || ready->state() != covplan::v1::Model::READY) return 1;
  covplan::v1::PlanOptions options;
  options.set_seed(1);
  auto first = admin.CreatePlanJob(model->name(), options);
  if (!first.ok() || admin.Watch(first->name(), nullptr, 600)->state() != Job::SUCCEEDED) return 1;
  const std::string mission = first->name();
  std::printf(
      "covplan_load_bench: %d planners, %d robots x 10 Hz, %d pollers x 1 Hz, a flood of "
      "%d jobs every 60 s; %.0f s; queue %d, 2 workers (server log %s)\n",
      kPlanners, kRobots, kPollers, kFloodJobs, seconds, kQueue, server.log_path().c_str());
  std::fflush(stdout);

  const auto start = Clock::now();
  const auto end = start + std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000));
  Record record;
  std::atomic<long> submitted{1}, succeeded{0}, planner_refused{0}, flood_accepted{0},
      flood_refused{0}, missions{0}, updates{0};
  std::atomic<int> max_queued_seen{0};
  std::mutex current_mu;
  std::vector<std::string> current(kPlanners, mission);  // the planners' jobs, for the pollers
  std::vector<std::thread> threads;

  for (int p = 0; p < kPlanners; ++p) {
    threads.emplace_back([&, p] {
      covplan::remote::RemoteClient client(address, 30);
      while (Clock::now() < end && submitted < max_jobs) {
        covplan::v1::PlanOptions o;
        o.set_seed(static_cast<uint64_t>(++submitted));
        auto job = client.CreatePlanJob(model->name(), o);
        if (!job.ok()) {
          if (job.status().code() == absl::StatusCode::kResourceExhausted) {
            ++planner_refused;  // a flood filled the queue: back off, as a client should
          } else {
            record.Error("CreatePlanJob", job.status());
          }
          std::this_thread::sleep_for(std::chrono::seconds(1));
          continue;
        }
        {
          std::lock_guard<std::mutex> lock(current_mu);
          current[p] = job->name();
        }
        Job j = *job;
        while (!Ended(j.state()) && Clock::now() < end) {
          std::this_thread::sleep_for(std::chrono::milliseconds(500));
          auto got = client.GetJob(job->name());
          if (!got.ok()) {
            record.Error("GetJob(planner)", got.status());
            continue;
          }
          j = *got;
        }
        if (j.state() == Job::SUCCEEDED) ++succeeded;
        if (j.state() == Job::FAILED || j.state() == Job::CANCELLED) {
          record.Error("job " + Job::State_Name(j.state()), absl::InternalError(j.error()));
        }
      }
    });
  }

  for (int r = 0; r < kRobots; ++r) {
    threads.emplace_back([&, r] {
      auto next = Clock::now() + std::chrono::milliseconds(r * 5);  // spread the robots
      while (Clock::now() < end) {
        covplan::robot::RobotSession session(address, mission);
        covplan::robot::PathFollower robot;
        bool done = false;
        while (!done && Clock::now() < end) {
          std::this_thread::sleep_until(next);
          next += std::chrono::milliseconds(100);  // 10 Hz
          covplan::v1::RobotUpdate u;
          if (robot.have_pose()) *u.mutable_position() = robot.pose();
          const auto t0 = Clock::now();
          auto events = session.Send(u);
          // The first update opens the session (loads the plan and its navmesh).
          record.Latency(robot.have_pose() ? "robot update" : "session open", MsSince(t0));
          ++updates;
          if (!events.ok()) {
            record.Error("RobotSession.Send", events.status());
            break;
          }
          for (const auto& e : *events) {
            robot.Take(e);
            done = done || e.kind() == covplan::v1::ExecutionEvent::DONE;
          }
          robot.Advance(0.3);  // 3 m/s: missions end, sessions start again
        }
        if (done) ++missions;
      }
    });
  }

  for (int q = 0; q < kPollers; ++q) {
    threads.emplace_back([&, q] {
      covplan::remote::RemoteClient client(address, 30);
      auto next = Clock::now() + std::chrono::milliseconds(q * 20);
      while (Clock::now() < end) {
        std::this_thread::sleep_until(next);
        next += std::chrono::seconds(1);
        std::string name;
        {
          std::lock_guard<std::mutex> lock(current_mu);
          name = current[q % kPlanners];
        }
        const auto t0 = Clock::now();
        auto job = client.GetJob(name);
        record.Latency("GetJob", MsSince(t0));
        if (!job.ok()) record.Error("GetJob(poller)", job.status());
      }
    });
  }

  threads.emplace_back([&] {
    covplan::remote::RemoteClient client(address, 30);
    for (auto at = start + std::chrono::seconds(30); at < end; at += std::chrono::seconds(60)) {
      std::this_thread::sleep_until(at);
      std::vector<std::string> accepted;
      for (int i = 0; i < kFloodJobs; ++i) {
        covplan::v1::PlanOptions o;
        o.set_seed(1000000 + static_cast<uint64_t>(++submitted));
        auto job = client.CreatePlanJob(model->name(), o);
        if (job.ok()) {
          accepted.push_back(job->name());
        } else if (job.status().code() == absl::StatusCode::kResourceExhausted) {
          ++flood_refused;
        } else {
          record.Error("CreatePlanJob(flood)", job.status());
        }
      }
      flood_accepted += static_cast<long>(accepted.size());
      auto jobs = client.ListJobs("load");
      if (jobs.ok()) {
        int queued = 0;
        for (const auto& j : *jobs) queued += j.state() == Job::QUEUED;
        max_queued_seen = std::max(max_queued_seen.load(), queued);
      } else {
        record.Error("ListJobs", jobs.status());
      }
      for (const auto& name : accepted) {
        if (auto c = client.CancelJob(name); !c.ok()) record.Error("CancelJob", c.status());
      }
    }
  });

  long rss_1min_kb = -1, rss_peak_kb = 0;
  int last_report = 0;
  while (Clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::seconds(1));
    const long rss = StatusKb(server.pid(), "VmRSS");
    rss_peak_kb = std::max(rss_peak_kb, rss);
    const int t = static_cast<int>(MsSince(start) / 1000);
    if (rss_1min_kb < 0 && t >= 60) rss_1min_kb = rss;
    if (t / 60 != last_report) {
      last_report = t / 60;
      std::fprintf(stderr, "  %4d s: %ld jobs done, %ld robot updates, %ld missions, RSS %.0f MB\n",
                   t, succeeded.load(), updates.load(), missions.load(), rss / 1024.0);
    }
  }
  for (auto& t : threads) t.join();
  const long rss_end_kb = StatusKb(server.pid(), "VmRSS");
  const long hwm_kb = StatusKb(server.pid(), "VmHWM");
  record.Print();
  std::printf(
      "  planning jobs: %ld succeeded; planners refused %ld times while a flood filled the "
      "queue\n",
      succeeded.load(), planner_refused.load());
  std::printf(
      "  floods: %ld jobs accepted, %ld refused with RESOURCE_EXHAUSTED; most jobs seen "
      "QUEUED %d (queue %d)\n",
      flood_accepted.load(), flood_refused.load(), max_queued_seen.load(), kQueue);
  std::printf("  robots: %ld updates, %ld missions completed\n", updates.load(), missions.load());
  std::printf(
      "  server memory: RSS %.0f MB at 1 min, %.0f MB at the end, peak %.0f MB "
      "(sampled), VmHWM %.0f MB\n",
      rss_1min_kb / 1024.0, rss_end_kb / 1024.0, rss_peak_kb / 1024.0, hwm_kb / 1024.0);
  const bool ok = record.ErrorCount() == 0 && flood_refused > 0 && max_queued_seen <= kQueue;
  std::printf("  %s\n", ok ? "OK" : "NOT OK");
  return ok ? 0 : 1;
}
