#include "core/util/file_io.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace covplan {
namespace {

TEST(FileIo, AtomicWriteThenRead) {
  const std::string dir = testing::TempDir() + "/file_io_test";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/a.bin";
  std::string bytes(100000, '\0');
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<char>(i * 7);
  ASSERT_TRUE(WriteFileAtomic(path, bytes).ok());
  ASSERT_TRUE(WriteFileAtomic(path, bytes).ok());  // overwrite works
  auto read = ReadFile(path);
  ASSERT_TRUE(read.ok());
  EXPECT_EQ(*read, bytes);
  // No temporary file is left behind.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
}

TEST(FileIo, ErrorsNameThePath) {
  auto missing = ReadFile("/nonexistent/x");
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(missing.status().message().find("/nonexistent/x"), std::string::npos);
  const auto s = WriteFileAtomic("/nonexistent/dir/x", "data");
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("/nonexistent/dir/x"), std::string::npos);
}

}  // namespace
}  // namespace covplan
