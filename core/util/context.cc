#include "core/util/context.h"

#include <algorithm>

namespace covplan {

void Context::StartTimer(std::string_view stage) {
  running_.emplace_back(std::string(stage), std::chrono::steady_clock::now());
}

void Context::StopTimer(std::string_view stage) {
  auto it = std::find_if(running_.rbegin(), running_.rend(),
                         [&](const auto& r) { return r.first == stage; });
  if (it == running_.rend()) return;
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - it->second).count();
  running_.erase(std::next(it).base());
  for (auto& [name, total] : timings_) {
    if (name == stage) {
      total += seconds;
      return;
    }
  }
  timings_.emplace_back(std::string(stage), seconds);
}

double Context::Seconds(std::string_view stage) const {
  for (const auto& [name, total] : timings_) {
    if (name == stage) return total;
  }
  return 0.0;
}

}  // namespace covplan
