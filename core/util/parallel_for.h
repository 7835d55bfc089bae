// ParallelFor(first, last, f): f(i) for every i in [first, last), on oneTBB's workers; the one
// parallel loop of the pipeline stages (occupancy, distance field, visibility, set cover, path
// costs, TSP restarts). Each f(i) must touch only its own outputs.
//
// Under ThreadSanitizer (COVPLAN_TSAN, set by CMake for COVPLAN_SANITIZE=thread) the loop runs on
// the calling thread: Debian's oneTBB is not built with TSan, so TSan cannot see its task joins
// and would report every loop's results, read after the loop returns, as races. What the TSan
// run checks is covplan's own threads: job workers, gRPC handlers, execution sessions, the
// model manager.
#ifndef COVPLAN_CORE_UTIL_PARALLEL_FOR_H_
#define COVPLAN_CORE_UTIL_PARALLEL_FOR_H_

#ifndef COVPLAN_TSAN
#include <tbb/parallel_for.h>
#endif

namespace covplan {

template <typename Index, typename F>
void ParallelFor(Index first, Index last, const F& f) {
#ifdef COVPLAN_TSAN
  for (Index i = first; i < last; ++i) f(i);
#else
  tbb::parallel_for(first, last, f);
#endif
}

}  // namespace covplan

#endif  // COVPLAN_CORE_UTIL_PARALLEL_FOR_H_
