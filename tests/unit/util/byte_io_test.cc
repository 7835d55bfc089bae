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
