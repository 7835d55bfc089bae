// Context: what every pipeline stage receives besides its data, after Recast's rcContext.
// It carries a log sink, a progress sink (stage name + fraction of that stage done), per-stage
// wall-clock timers, and a cancellation token. Stages never print and never own threads of the
// caller; the CLI prints, the server forwards to its job manager.
#ifndef COVPLAN_CORE_UTIL_CONTEXT_H_
#define COVPLAN_CORE_UTIL_CONTEXT_H_

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/status.h"

namespace covplan {

enum class LogLevel { kInfo, kWarning, kError };

// One progress report: the stage, the share of it done, and for a stage that works through a
// known number of items (the reward stage's candidates, the navmesh's tiles) how many of them
// are done; total 0 when the stage does not count items.
struct ProgressReport {
  std::string_view stage;
  double fraction = 0;
  uint64_t items_done = 0;
  uint64_t items_total = 0;
  std::string_view items_unit;  // what the items are, plural ("candidates")
};

class Context {
 public:
  using LogSink = std::function<void(LogLevel, std::string_view)>;
  using ProgressSink = std::function<void(const ProgressReport&)>;

  Context() = default;
  Context(LogSink log, ProgressSink progress)
      : log_(std::move(log)), progress_(std::move(progress)) {}

  void Log(LogLevel level, std::string_view message) const {
    if (log_) log_(level, message);
  }
  void Warn(std::string_view message) {
    warnings_.emplace_back(message);
    Log(LogLevel::kWarning, message);
  }
  const std::vector<std::string>& warnings() const { return warnings_; }

  void Progress(std::string_view stage, double fraction) const {
    if (progress_) progress_(ProgressReport{stage, fraction, 0, 0, {}});
  }
  // done of total items (total > 0), the stage's fraction scaled to at most fraction_cap.
  void Progress(std::string_view stage, uint64_t done, uint64_t total, std::string_view unit,
                double fraction_cap = 0.999) const {
    if (!progress_ || total == 0) return;
    progress_(
        ProgressReport{stage, static_cast<double>(done) / total * fraction_cap, done, total, unit});
  }
  void Progress(const ProgressReport& report) const {
    if (progress_) progress_(report);
  }

  // The token is owned by the caller (e.g. a job); null means "never cancelled".
  void set_cancel_token(const std::atomic<bool>* token) { cancel_ = token; }
  const std::atomic<bool>* cancel_token() const { return cancel_; }
  bool cancelled() const { return cancel_ != nullptr && cancel_->load(std::memory_order_relaxed); }
  absl::Status CheckCancelled(std::string_view stage) const {
    if (!cancelled()) return absl::OkStatus();
    return absl::CancelledError(std::string("cancelled during ") + std::string(stage));
  }

  // Stage timings in order of first start; a stage started twice accumulates.
  void StartTimer(std::string_view stage);
  void StopTimer(std::string_view stage);
  const std::vector<std::pair<std::string, double>>& timings() const { return timings_; }
  double Seconds(std::string_view stage) const;

 private:
  LogSink log_;
  ProgressSink progress_;
  const std::atomic<bool>* cancel_ = nullptr;
  std::vector<std::string> warnings_;
  std::vector<std::pair<std::string, double>> timings_;
  std::vector<std::pair<std::string, std::chrono::steady_clock::time_point>> running_;
};

// Times one stage for the lifetime of the object and reports progress 0 and 1 around it.
class ScopedStage {
 public:
  ScopedStage(Context& ctx, std::string_view stage) : ctx_(ctx), stage_(stage) {
    ctx_.StartTimer(stage_);
    ctx_.Progress(stage_, 0.0);
  }
  ~ScopedStage() {
    ctx_.StopTimer(stage_);
    ctx_.Progress(stage_, 1.0);
  }
  ScopedStage(const ScopedStage&) = delete;
  ScopedStage& operator=(const ScopedStage&) = delete;

 private:
  Context& ctx_;
  std::string stage_;
};

}  // namespace covplan

#endif  // COVPLAN_CORE_UTIL_CONTEXT_H_
