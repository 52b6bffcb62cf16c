#include "io/text/line_cursor.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace mocarc::io::text {
namespace {

std::vector<std::string> texts(const std::vector<Token>& line) {
  std::vector<std::string> out;
  for (const Token& t : line) out.emplace_back(t.text);
  return out;
}

TEST(LineCursor, SkipsBlankAndCommentLinesAndSplitsAtBlanks) {
  LineCursor lines("# comment\n\n  a\tb \r\n:section x\n");
  const std::vector<Token>* line = lines.peek();
  ASSERT_NE(line, nullptr);
  EXPECT_EQ(texts(*line), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ((*line)[0].column, 3);
  EXPECT_EQ((*line)[1].column, 5);
  EXPECT_EQ(lines.line_number(), 3);
  EXPECT_FALSE(lines.at_section_end());
  lines.consume();
  EXPECT_TRUE(lines.at_section_end());
  EXPECT_EQ(lines.line_number(), 4);
  lines.consume();
  EXPECT_EQ(lines.peek(), nullptr);
  EXPECT_TRUE(lines.at_section_end());
}

TEST(LineCursor, PeekStaysOnTheLineUntilConsumed) {
  LineCursor lines("one\ntwo");
  EXPECT_EQ(texts(*lines.peek()), std::vector<std::string>{"one"});
  EXPECT_EQ(texts(*lines.peek()), std::vector<std::string>{"one"});
  EXPECT_EQ(lines.line_offset(), 0u);
  lines.consume();
  EXPECT_EQ(texts(*lines.peek()), std::vector<std::string>{"two"});
  EXPECT_EQ(lines.line_offset(), 4u);
}

TEST(LineCursor, AnEmptyTextHasNoLines) {
  LineCursor lines("");
  EXPECT_EQ(lines.peek(), nullptr);
  EXPECT_EQ(lines.line_number(), 1);
}

}  // namespace
}  // namespace mocarc::io::text
