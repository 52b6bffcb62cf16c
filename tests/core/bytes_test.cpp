#include "core/bytes.h"

#include <gtest/gtest.h>

#include <limits>

namespace mocarc {
namespace {

TEST(Bytes, VarintsRoundTripAtTheEdges) {
  ByteWriter w;
  const std::int64_t values[] = {0,
                                 1,
                                 -1,
                                 63,
                                 -64,
                                 64,
                                 1 << 20,
                                 std::numeric_limits<std::int64_t>::max(),
                                 std::numeric_limits<std::int64_t>::min()};
  for (std::int64_t v : values) w.svarint(v);
  w.varint(std::numeric_limits<std::uint64_t>::max());
  w.f64(-0.125);
  w.string("hips");
  const Bytes bytes = w.take();
  ByteReader r(bytes, "test");
  for (std::int64_t v : values) {
    std::int64_t got = 0;
    ASSERT_TRUE(r.svarint(got));
    EXPECT_EQ(got, v);
  }
  std::uint64_t big = 0;
  ASSERT_TRUE(r.varint(big));
  EXPECT_EQ(big, std::numeric_limits<std::uint64_t>::max());
  double d = 0;
  ASSERT_TRUE(r.f64(d));
  EXPECT_EQ(d, -0.125);
  std::string s;
  ASSERT_TRUE(r.string(s, 16));
  EXPECT_EQ(s, "hips");
  EXPECT_TRUE(r.at_end());
}

TEST(Bytes, ReaderReportsTruncationWithPosition) {
  const Bytes bytes = {0x80, 0x80};
  ByteReader r(bytes, "block");
  std::uint64_t v;
  EXPECT_FALSE(r.varint(v));
  EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
  EXPECT_EQ(r.error().message, "block: at byte 2: truncated varint");
  ByteReader r2(bytes, "block");
  std::string s;
  EXPECT_FALSE(r2.string(s, 1));
}

TEST(Bytes, StringLengthIsCapped) {
  ByteWriter w;
  w.string(std::string(100, 'x'));
  const Bytes bytes = w.take();
  ByteReader r(bytes, "names");
  std::string s;
  EXPECT_FALSE(r.string(s, 99));
  EXPECT_NE(r.error().message.find("over the cap"), std::string::npos);
}

}  // namespace
}  // namespace mocarc
