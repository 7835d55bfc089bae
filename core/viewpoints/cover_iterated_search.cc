#include "core/viewpoints/cover_iterated_search.h"

#include <algorithm>
#include <chrono>
#include <random>

#include "core/viewpoints/internal/cover_state.h"

namespace covplan {
namespace {

using internal::CoverState;

// A draw in [0, n), n > 0: the engine's raw output, so the sequence is the same everywhere
// (the standard's distributions are not).
size_t Draw(std::mt19937_64& rng, size_t n) { return static_cast<size_t>(rng() % n); }

constexpr size_t kPartnerPool = 5;  // the closest selected candidates a ruin draws from
constexpr size_t kMaxPartners = 2;

// Scratch space of one search, cleared after each iteration.
struct Scratch {
  explicit Scratch(const CoverInstance& in)
      : shared(in.candidate_count, 0),
        score(in.candidate_count, 0),
        tabu(in.candidate_count, 0),
        lost_mark(in.group_count(), 0) {}
  std::vector<uint64_t> shared, score;
  std::vector<char> tabu, lost_mark;  // lost_mark: 1 lost and uncovered, 2 lost and covered again
  std::vector<uint32_t> partners, removed, added, dropped, lost, pool, ties;
  uint64_t work = 0;  // list entries visited: the deterministic measure of the search's time
};

// Step 1: removes `a` and up to kMaxPartners selected candidates among the kPartnerPool that
// share the most weight with it (the lower index on ties).
void Ruin(const CoverInstance& in, CoverState& s, uint32_t a, std::mt19937_64& rng, Scratch& w) {
  w.partners.clear();
  w.work += s.groups(a).size();
  for (uint32_t g : s.groups(a)) {
    if (s.count(g) < 2) continue;
    w.work += s.candidates(g).size();
    for (uint32_t b : s.candidates(g)) {
      if (b == a || !s.selected(b)) continue;
      if (w.shared[b] == 0) w.partners.push_back(b);
      w.shared[b] += in.group_weight[g];
    }
  }
  std::sort(w.partners.begin(), w.partners.end(), [&](uint32_t x, uint32_t y) {
    return w.shared[x] != w.shared[y] ? w.shared[x] > w.shared[y] : x < y;
  });
  for (uint32_t b : w.partners) w.shared[b] = 0;
  if (w.partners.size() > kPartnerPool) w.partners.resize(kPartnerPool);
  w.removed.assign(1, a);
  const size_t extra = Draw(rng, kMaxPartners + 1);
  for (size_t k = 0; k < extra && !w.partners.empty(); ++k) {
    const size_t i = Draw(rng, w.partners.size());
    w.removed.push_back(w.partners[i]);
    w.partners.erase(w.partners.begin() + static_cast<ptrdiff_t>(i));
  }
  for (uint32_t c : w.removed) {
    s.Remove(c);
    w.tabu[c] = 1;
    w.work += s.groups(c).size();
  }
}

// Step 2: greedy repair by the weight of the lost groups each candidate covers.
void Recreate(const CoverInstance& in, CoverState& s, uint64_t required, std::mt19937_64& rng,
              Scratch& w) {
  w.lost.clear();
  for (uint32_t c : w.removed) {
    w.work += s.groups(c).size();
    for (uint32_t g : s.groups(c)) {
      if (s.count(g) == 0 && w.lost_mark[g] == 0) {
        w.lost_mark[g] = 1;
        w.lost.push_back(g);
      }
    }
  }
  w.pool.clear();
  for (uint32_t g : w.lost) {
    w.work += s.candidates(g).size();
    for (uint32_t c : s.candidates(g)) {
      if (w.score[c] == 0) w.pool.push_back(c);
      w.score[c] += in.group_weight[g];
    }
  }
  w.added.clear();
  while (s.covered() < required) {
    uint64_t best = 0;
    for (int pass = 0; pass < 2 && best == 0; ++pass) {  // the removed ones only as a last resort
      w.ties.clear();
      for (uint32_t c : w.pool) {
        if ((pass == 0 && w.tabu[c]) || s.selected(c) || w.score[c] < best) continue;
        if (w.score[c] > best) {
          best = w.score[c];
          w.ties.clear();
        }
        w.ties.push_back(c);
      }
    }
    if (best == 0) break;  // not expected: the removed candidates cover every lost group
    const uint32_t c = w.ties[Draw(rng, w.ties.size())];
    s.Add(c);
    w.added.push_back(c);
    w.work += w.pool.size() + 2 * s.groups(c).size();
    for (uint32_t g : s.groups(c)) {
      if (w.lost_mark[g] != 1) continue;
      w.lost_mark[g] = 2;
      w.work += s.candidates(g).size();
      for (uint32_t d : s.candidates(g)) w.score[d] -= in.group_weight[g];
    }
  }
  for (uint32_t c : w.pool) w.score[c] = 0;
  for (uint32_t g : w.lost) w.lost_mark[g] = 0;
  for (uint32_t c : w.removed) w.tabu[c] = 0;
}

}  // namespace

IteratedSearchResult IteratedCoverSearch(const CoverInstance& in, uint64_t required,
                                         std::vector<uint32_t> start,
                                         const IteratedSearchOptions& o) {
  IteratedSearchResult out;
  std::sort(start.begin(), start.end());
  start.erase(std::unique(start.begin(), start.end()), start.end());
  CoverState s(in, start);
  out.chosen = start;
  if (s.covered() < required || start.empty()) return out;
  const auto started = std::chrono::steady_clock::now();
  std::mt19937_64 rng(o.seed);
  Scratch w(in);
  int last_improvement = 0;
  for (int it = 0; it < o.max_iterations && (o.max_work == 0 || w.work < o.max_work); ++it) {
    if (o.cancel != nullptr && o.cancel->load(std::memory_order_relaxed)) {
      out.cancelled = true;
      break;
    }
    if (o.time_limit_s > 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count() >
            o.time_limit_s) {
      out.time_limited = true;
      break;
    }
    if (o.max_idle_iterations > 0 && it - last_improvement >= o.max_idle_iterations) break;
    if (s.size() == 0) break;  // required is 0: nothing left to move
    out.iterations = it + 1;
    const std::vector<uint32_t> before = s.Chosen();
    w.work += in.candidate_count;  // Chosen()
    Ruin(in, s, before[Draw(rng, before.size())], rng, w);
    Recreate(in, s, required, rng, w);
    w.dropped.clear();
    if (s.covered() >= required) {
      for (int64_t r = 0; r >= 0;) {
        w.work += 2 * in.candidate_count;  // Chosen() and the scan for the selected
        for (uint32_t c : s.Chosen()) w.work += s.groups(c).size();  // each candidate's Own
        r = s.RemoveOneRedundant(required);
        if (r >= 0) w.dropped.push_back(static_cast<uint32_t>(r));
      }
    }
    if (s.covered() >= required && s.size() <= before.size()) {
      if (s.size() < out.chosen.size()) {
        out.chosen = s.Chosen();
        ++out.improvements;
        last_improvement = it + 1;
      }
      continue;
    }
    // Restore `before`: only the candidates this iteration touched can differ.
    for (const auto* list : {&w.added, &w.dropped, &w.removed}) {
      for (uint32_t c : *list) {
        const bool want = std::binary_search(before.begin(), before.end(), c);
        if (s.selected(c) == want) continue;
        if (want) {
          s.Add(c);
        } else {
          s.Remove(c);
        }
      }
    }
  }
  out.work = w.work;
  return out;
}

}  // namespace covplan
