// Transparent huge pages for the heap. The planner allocates and first touches gigabytes
// (visibility sets, distance field blocks, bundle files); with 4 KiB pages every first touch is
// a page fault, and on virtual machines a fault is expensive: on the 2-core benchmark machine a
// plan of the Willow Garage office took 11.1 s with 4 KiB pages and 9.1 s with huge pages.
//
// glibc's malloc backs its heaps with huge pages (madvise(MADV_HUGEPAGE)) when the tunable
// glibc.malloc.hugetlb=1 is set, and reads tunables only when a process starts
// (GLIBC_TUNABLES; glibc 2.35 and later). ReexecWithHugePages, called first in main(), starts the
// program again in place (execv of /proc/self/exe: same pid and arguments) with the tunable
// added to its environment, which the programs it starts inherit (the converter gains as
// well). It execs at most once, and not at all: when the tunable is already set, when
// COVPLAN_HUGE_PAGES=0, when the kernel's transparent huge pages are not in "madvise" mode
// ("always" needs no tunable, "never" takes none), in secure-execution mode, when started
// through the dynamic loader or under valgrind, in sanitizer builds, with an older glibc, or
// when the exec fails (it then runs on as it is). Not thread-safe: call it before any thread
// starts.
#ifndef COVPLAN_CORE_UTIL_HUGE_PAGES_H_
#define COVPLAN_CORE_UTIL_HUGE_PAGES_H_

namespace covplan {

void ReexecWithHugePages(char** argv);

}  // namespace covplan

#endif  // COVPLAN_CORE_UTIL_HUGE_PAGES_H_
