#include "core/util/huge_pages.h"

#include <gnu/libc-version.h>
#include <sys/auxv.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

namespace covplan {
namespace {

#ifdef COVPLAN_SANITIZED
constexpr bool kSanitizedBuild = true;
#else
constexpr bool kSanitizedBuild = false;
#endif
constexpr char kTunable[] = "glibc.malloc.hugetlb";
constexpr char kReexecMark[] = "COVPLAN_HUGE_PAGES_REEXEC";

bool GlibcHasTunable() {
  int major = 0, minor = 0;
  return std::sscanf(gnu_get_libc_version(), "%d.%d", &major, &minor) == 2 &&
         (major > 2 || (major == 2 && minor >= 35));
}

// glibc's tunable asks for huge pages with madvise; in "always" mode the kernel backs the heap
// with them anyway, in "never" not at all.
bool KernelHugePagesOnRequest() {
  std::ifstream in("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string line;
  return std::getline(in, line) && line.find("[madvise]") != std::string::npos;
}

bool UnderValgrind() {
  const char* preload = std::getenv("LD_PRELOAD");
  return preload != nullptr && std::strstr(preload, "vgpreload") != nullptr;
}

}  // namespace

void ReexecWithHugePages(char** argv) {
  if (kSanitizedBuild) return;  // the sanitizers' allocators take no glibc tunables
  // Once at most: the new image finds the mark (glibc may drop the tunable itself, e.g. for a
  // program with file capabilities, and must not make us exec again).
  if (std::getenv(kReexecMark) != nullptr) {
    unsetenv(kReexecMark);
    return;
  }
  const char* opt_out = std::getenv("COVPLAN_HUGE_PAGES");
  if (opt_out != nullptr && std::strcmp(opt_out, "0") == 0) return;
  const char* tunables_env = std::getenv("GLIBC_TUNABLES");
  const std::string tunables = tunables_env != nullptr ? tunables_env : "";
  if (tunables.find(kTunable) != std::string::npos) return;
  // Not in secure-execution mode (setuid, capabilities: glibc ignores the tunable), not when
  // started through the dynamic loader (/proc/self/exe is then the loader) nor under valgrind
  // (its exec of /proc/self/exe would leave the program unchecked).
  if (getauxval(AT_SECURE) != 0 || getauxval(AT_BASE) == 0 || UnderValgrind()) return;
  if (!GlibcHasTunable() || !KernelHugePagesOnRequest()) return;
  const std::string value = (tunables.empty() ? "" : tunables + ":") + kTunable + "=1";
  if (setenv("GLIBC_TUNABLES", value.c_str(), 1) != 0) return;
  if (setenv(kReexecMark, "1", 1) != 0) return;
  execv("/proc/self/exe", argv);
  // The exec failed (no /proc, say): run on as we are, the environment as it was.
  unsetenv(kReexecMark);
  if (tunables_env != nullptr) {
    setenv("GLIBC_TUNABLES", tunables.c_str(), 1);
  } else {
    unsetenv("GLIBC_TUNABLES");
  }
}

}  // namespace covplan
