// The converter's process boundary: whatever the child does (crash, hang, fail), the parent
// gets a result it can describe, and goes on. Children are /bin/sh one-liners.
#include "core/util/child_process.h"

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <string>

#include "tests/unit/model/test_meshes.h"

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

// What assimp did on a fuzzed GLB (a null read): the parent sees the signal, not a crash.
TEST(ChildProcess, ACrashIsASignalThatIsSaid) {
  const ChildResult r = Sh("kill -SEGV $$");
  ASSERT_TRUE(r.started);
  EXPECT_EQ(r.signal, SIGSEGV);
  EXPECT_NE(DescribeFailure(r, 30).find("the importer crashed (signal 11"), std::string::npos)
      << DescribeFailure(r, 30);
}

TEST(ChildProcess, AHangIsKilledAtItsTimeLimit) {
  const auto start = std::chrono::steady_clock::now();
  const ChildResult r = Sh("sleep 60", 1);
  const double waited_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_TRUE(r.timed_out);
  EXPECT_LT(waited_s, 30);  // killed, not waited out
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

TEST(ChildProcess, AMissingProgramIsAnExitCode) {
  const ChildResult r = RunChild({"/nonexistent/covplan"}, ScratchDir(), 30);
  ASSERT_TRUE(r.started);  // fork worked; exec did not
  EXPECT_EQ(r.exit_code, 127);
  EXPECT_EQ(DescribeFailure(r, 30), "the converter exited with code 127");
}

}  // namespace
}  // namespace covplan
