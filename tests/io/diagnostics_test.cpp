#include "io/text/diagnostics.h"

#include <gtest/gtest.h>

#include <string>

namespace mocarc::io::text {
namespace {

TEST(Diagnostics, QuotedEscapesControlBytesAsHex) {
  EXPECT_EQ(text::quoted("ab"), "'ab'");
  EXPECT_EQ(text::quoted(std::string("a\x01\x7f", 3)), "'a\\x01\\x7f'");
  EXPECT_EQ(text::quoted("tab\there"), "'tab\\x09here'");
}

TEST(Diagnostics, QuotedCutsLongTokens) {
  const std::string long_token(50, 'x');
  EXPECT_EQ(text::quoted(long_token), "'" + std::string(40, 'x') + "...'");
  EXPECT_EQ(text::quoted(std::string(40, 'y')), "'" + std::string(40, 'y') + "'");
}

TEST(Diagnostics, HexByteNamesTheByte) {
  EXPECT_EQ(hex_byte('\x1f'), "0x1f");
  EXPECT_EQ(hex_byte('\xff'), "0xff");
}

TEST(Diagnostics, PositionCountsLinesAndByteColumns) {
  const std::string text = "ab\ncd\r\nef";
  EXPECT_EQ(position_of(text, 0).line, 1);
  EXPECT_EQ(position_of(text, 0).column, 1);
  EXPECT_EQ(position_of(text, 4).line, 2);
  EXPECT_EQ(position_of(text, 4).column, 2);
  EXPECT_EQ(position_of(text, 7).line, 3);
  EXPECT_EQ(position_of(text, 7).column, 1);
  // Past the end: the end of the text.
  EXPECT_EQ(position_of(text, 100).line, 3);
  EXPECT_EQ(position_of(text, 100).column, 3);
}

TEST(Diagnostics, ErrorAtSaysFileLineAndColumn) {
  const Error e = error_at("walk.bvh", 1204, 17, "expected 96 values, found 95");
  EXPECT_EQ(e.code, ErrorCode::kInvalidInput);
  EXPECT_EQ(e.message, "walk.bvh:1204:17: expected 96 values, found 95");
}

}  // namespace
}  // namespace mocarc::io::text
