// The converter's process boundary: whatever the child does (crash, hang, fail), the parent
// gets a result it can describe, and goes on. Children are /bin/sh one-liners.
#include "core/util/child_process.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <string>

#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

// A folder per test: CTest runs the tests of this file in parallel processes.
std::string ScratchDir() {
  return testing_util::FreshDir(std::string("child_process_") +
                                testing::UnitTest::GetInstance()->current_test_info()->name());
}

ChildResult Sh(const std::string& script, double timeout_s = 30) {
  return RunChild({"/bin/sh", "-c", script}, ScratchDir(), timeout_s);
}

TEST(ChildProcess, OutputAndExitCodeComeBack) {
  const ChildResult r = Sh("echo converted; echo 'covplan: error: no triangles' >&2; exit 3");
  ASSERT_TRUE(r.started);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(r.signal, 0);
  EXPECT_EQ(r.out, "converted\n");
  EXPECT_EQ(DescribeFailure(r, 30), "no triangles");  // the last stderr line, prefix dropped
}

// The child's peak memory comes back: a shell holding a 60 MB string, against one that does
// nothing.
TEST(ChildProcess, ThePeakResidentSetComesBack) {
  const ChildResult big = Sh("x=$(head -c 60000000 /dev/zero | tr '\\0' a); echo ${#x}");
  ASSERT_EQ(big.exit_code, 0) << big.err;
  EXPECT_EQ(big.out, "60000000\n");
  EXPECT_GT(big.peak_rss_bytes, 60'000'000u);
  const ChildResult small = Sh("true");
  ASSERT_EQ(small.exit_code, 0);
  EXPECT_GT(small.peak_rss_bytes, 0u);
  EXPECT_LT(small.peak_rss_bytes, 30'000'000u);
}

// A child that dies by a signal (as assimp does on some GLB files): the parent sees the signal,
// not a crash.
TEST(ChildProcess, ACrashIsASignalThatIsSaid) {
  const ChildResult r = Sh("kill -SEGV $$");
  ASSERT_TRUE(r.started);
  EXPECT_EQ(r.signal, SIGSEGV);
  EXPECT_NE(DescribeFailure(r, 30).find("the importer crashed on the file (signal 11"),
            std::string::npos)
      << DescribeFailure(r, 30);
}

TEST(ChildProcess, AHangIsKilledAtItsTimeLimit) {
  const ChildResult r = Sh("sleep 60", 1);
  EXPECT_TRUE(r.timed_out);
  EXPECT_EQ(r.signal, SIGKILL) << "killed, not waited out";
  EXPECT_EQ(DescribeFailure(r, 1), "conversion timed out after 1 s");
}

// The converter's memory limit (--conversion-memory-bytes): an allocation past it fails in
// the child, which reports it; the parent goes on. Sanitized builds do not set the limit (their
// shadow memory needs terabytes of address space), so there is nothing to see there.
TEST(ChildProcess, AnAllocationPastTheMemoryLimitFailsInTheChild) {
#ifdef COVPLAN_SANITIZED
  GTEST_SKIP() << "sanitized builds run the converter without its memory limit";
#endif
  const std::vector<std::string> allocate_256_mb = {"/usr/bin/python3", "-c",
                                                    "bytearray(1 << 28); print('allocated')"};
  const ChildResult r = RunChild(allocate_256_mb, ScratchDir(), 30, uint64_t{128} << 20);
  ASSERT_TRUE(r.started);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(DescribeFailure(r, 30), "MemoryError");
  // The same allocation without the limit goes through.
  const ChildResult unlimited = RunChild(allocate_256_mb, ScratchDir(), 30);
  EXPECT_EQ(unlimited.exit_code, 0);
  EXPECT_EQ(unlimited.out, "allocated\n");
}

// The converter's CPU-time, stack and address-space limits, each ending a child the way it
// would end an importer gone wrong; the parent reads what happened.
TEST(ChildProcess, ABusyChildEndsAtItsCpuTimeLimit) {
  ChildLimits limits;
  limits.cpu_s = 1;
  limits.timeout_s = 60;
  const ChildResult r = RunChild({"/bin/sh", "-c", "while :; do :; done"}, ScratchDir(), limits);
  EXPECT_FALSE(r.timed_out);
  EXPECT_EQ(r.signal, SIGXCPU);
}

// A recursion that takes 64 KB of stack a call, 4 MB deep.
volatile int recursion_depth = 64;
int Recurse(int depth) {
  volatile char frame[64 << 10];
  frame[depth % sizeof frame] = static_cast<char>(depth);
  if (depth >= recursion_depth) return frame[0];
  return Recurse(depth + 1) + frame[0];
}

TEST(ChildProcess, ARunawayRecursionEndsAtItsStackLimit) {
  ChildLimits limits;
  limits.stack_bytes = 1 << 20;
  limits.timeout_s = 60;
  const ChildResult r = RunForked([](int) { return Recurse(0) > 1000 ? 1 : 0; }, limits);
  EXPECT_FALSE(r.timed_out);
#ifdef COVPLAN_SANITIZED
  EXPECT_TRUE(r.signal == SIGSEGV || r.exit_code != 0);  // the sanitizer reports the overflow
#else
  EXPECT_EQ(r.signal, SIGSEGV);
#endif
  // With room for it the same recursion ends.
  limits.stack_bytes = 64 << 20;
  const ChildResult fits = RunForked([](int) { return Recurse(0) > 1000 ? 1 : 0; }, limits);
  EXPECT_EQ(fits.signal, 0);
  EXPECT_EQ(fits.exit_code, 0);
}

TEST(ChildProcess, AnAddressSpaceLimitRefusesLargeMappings) {
#ifdef COVPLAN_SANITIZED
  GTEST_SKIP() << "sanitized builds run the converter without its address-space limit";
#endif
  ChildLimits limits;
  limits.address_space_bytes = uint64_t{512} << 20;
  limits.timeout_s = 60;
  // A 1 GB mapping never written to: RLIMIT_DATA would allow it, RLIMIT_AS does not.
  const ChildResult r =
      RunChild({"/usr/bin/python3", "-c", "import mmap; mmap.mmap(-1, 1 << 30); print('mapped')"},
               ScratchDir(), limits);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.out, "");
}

TEST(ChildProcess, AForkedBodyReportsItsExitCodeAndMessage) {
  const ChildResult ok = RunForked(
      [](int fd) {
        const char text[] = "3\nno triangles";
        return write(fd, text, sizeof text - 1) > 0 ? 7 : 8;
      },
      ChildLimits());
  ASSERT_TRUE(ok.started);
  EXPECT_EQ(ok.exit_code, 7);
  EXPECT_EQ(ok.out, "3\nno triangles");
  const ChildResult crash = RunForked(
      [](int) {
        abort();
        return 0;
      },
      ChildLimits());
  EXPECT_EQ(crash.signal, SIGABRT);
  ChildLimits short_time;
  short_time.timeout_s = 0.5;
  const ChildResult hang = RunForked(
      [](int) {
        for (;;) pause();
        return 0;
      },
      short_time);
  EXPECT_TRUE(hang.timed_out);
}

TEST(ChildProcess, AMissingProgramIsAnExitCode) {
  const ChildResult r = RunChild({"/nonexistent/covplan"}, ScratchDir(), 30);
  ASSERT_TRUE(r.started);  // fork worked; exec did not
  EXPECT_EQ(r.exit_code, 127);
  EXPECT_EQ(DescribeFailure(r, 30), "the converter exited with code 127");
}

}  // namespace
}  // namespace covplan
