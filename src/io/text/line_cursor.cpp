#include "io/text/line_cursor.h"

namespace mocarc::io::text {

namespace {
bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }
}  // namespace

const std::vector<Token>* LineCursor::peek() {
  while (!has_line_) {
    if (position_ >= text_.size()) return nullptr;
    std::size_t end = text_.find('\n', position_);
    if (end == std::string_view::npos) end = text_.size();
    const std::string_view line = text_.substr(position_, end - position_);
    line_offset_ = position_;
    position_ = end + 1;
    ++line_number_;
    tokenize(line);
    has_line_ = !tokens_.empty() && tokens_[0].text[0] != '#';
  }
  return &tokens_;
}

bool LineCursor::at_section_end() {
  const std::vector<Token>* line = peek();
  return line == nullptr || (*line)[0].text[0] == ':';
}

void LineCursor::tokenize(std::string_view line) {
  tokens_.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_blank(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !is_blank(line[i])) ++i;
    if (i > start) {
      tokens_.push_back({line.substr(start, i - start), static_cast<long long>(start) + 1});
    }
  }
}

}  // namespace mocarc::io::text
