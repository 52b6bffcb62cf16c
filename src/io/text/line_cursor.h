// A cursor over a text's significant lines, each split into blank-separated tokens: what the
// line-oriented readers (ASF, AMC) walk.
#pragma once

#include <cstddef>
#include <string_view>
#include <vector>

namespace mocarc::io::text {

struct Token {
  std::string_view text;
  long long column = 0;  // 1-based byte column
};

// Walks the text one line at a time (LF or CRLF), yielding the lines that hold something other
// than blanks and `#` comments, split at blanks (space, tab, CR, VT, FF).
class LineCursor {
 public:
  explicit LineCursor(std::string_view text) : text_(text) {}

  // The next significant line, or nullptr at the end of the text. Stays valid until consume().
  const std::vector<Token>* peek();
  void consume() { has_line_ = false; }
  // Byte offset in the text of the line of the last peek().
  std::size_t line_offset() const { return line_offset_; }
  // The line of the last peek(); after the end, the last line of the text.
  long long line_number() const { return line_number_ == 0 ? 1 : line_number_; }
  // True at the end of the text or when the next significant line opens a section (":name").
  bool at_section_end();

 private:
  void tokenize(std::string_view line);

  std::string_view text_;
  std::size_t position_ = 0;
  std::size_t line_offset_ = 0;
  long long line_number_ = 0;
  bool has_line_ = false;
  std::vector<Token> tokens_;
};

}  // namespace mocarc::io::text
