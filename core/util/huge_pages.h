// Transparent huge pages for the heap. The planner allocates and first touches gigabytes
// (visibility sets, distance field blocks, bundle files); with 4 KiB pages every first touch is
// a page fault, and on virtual machines a fault is expensive: on the 2-core benchmark machine a
// plan of the Willow Garage office took 11.1 s with 4 KiB pages and 9.1 s with huge pages.
//
// glibc's malloc backs its heaps with huge pages (madvise(MADV_HUGEPAGE)) when the tunable
// glibc.malloc.hugetlb=1 is set, and reads tunables only when a process starts
// (GLIBC_TUNABLES; glibc 2.35 and later). ReexecWithHugePages, called first in main(), starts the
// program again in place (execv of /proc/self/exe: same pid, arguments and environment) with
// the tunable added. It returns without doing so when the tunable is already set (so at most
// one exec), when COVPLAN_HUGE_PAGES=0, when the kernel's transparent huge pages are off
// ("never"), when glibc is older, or when the exec fails. Not thread-safe: call it before any
// thread starts.
#ifndef COVPLAN_CORE_UTIL_HUGE_PAGES_H_
#define COVPLAN_CORE_UTIL_HUGE_PAGES_H_

namespace covplan {

void ReexecWithHugePages(char** argv);

}  // namespace covplan

#endif  // COVPLAN_CORE_UTIL_HUGE_PAGES_H_
