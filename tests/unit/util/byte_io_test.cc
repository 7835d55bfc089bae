#include "core/util/byte_io.h"

#include <gtest/gtest.h>

namespace covplan {
namespace {

TEST(ByteIo, RoundTrip) {
  ByteWriter w;
  w.Put<uint32_t>(42);
  w.PutVector(std::vector<double>{1.5, -2.0});
  w.PutString("hello");
  ByteReader r(w.bytes());
  uint32_t a = 0;
  std::vector<double> v;
  std::string s;
  ASSERT_TRUE(r.Get(a));
  ASSERT_TRUE(r.GetVector(v));
  ASSERT_TRUE(r.GetString(s));
  EXPECT_TRUE(r.AtEnd());
  EXPECT_EQ(a, 42u);
  EXPECT_EQ(v, (std::vector<double>{1.5, -2.0}));
  EXPECT_EQ(s, "hello");
}

// Empty vectors have no storage (data() may be null): written and read without touching it.
TEST(ByteIo, EmptyVectorsRoundTrip) {
  ByteWriter w;
  w.PutVector(std::vector<float>());
  w.PutVector(std::vector<uint32_t>{3});
  ByteReader r(w.bytes());
  std::vector<float> empty{1.0f};
  std::vector<uint32_t> one;
  ASSERT_TRUE(r.GetVector(empty));
  ASSERT_TRUE(r.GetVector(one));
  EXPECT_TRUE(empty.empty());
  EXPECT_EQ(one, std::vector<uint32_t>{3});
  EXPECT_TRUE(r.AtEnd());
}

TEST(ByteIo, TruncatedInputFailsInsteadOfOverreading) {
  ByteWriter w;
  w.PutVector(std::vector<uint64_t>(10, 7));
  const std::string bytes = w.bytes().substr(0, w.bytes().size() - 1);
  ByteReader r(bytes);
  std::vector<uint64_t> v;
  EXPECT_FALSE(r.GetVector(v));
  // A huge announced length is refused too.
  ByteWriter big;
  big.Put<uint64_t>(uint64_t{1} << 60);
  ByteReader r2(big.bytes());
  EXPECT_FALSE(r2.GetVector(v));
}

}  // namespace
}  // namespace covplan
