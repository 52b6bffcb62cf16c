#include "io/text/diagnostics.h"

#include <cstring>

namespace mocarc::io::text {

namespace {
constexpr char kHex[] = "0123456789abcdef";
}

std::string quoted(std::string_view token) {
  constexpr std::size_t kShown = 40;
  std::string out = "'";
  for (std::size_t i = 0; i < token.size() && i < kShown; ++i) {
    const auto u = static_cast<unsigned char>(token[i]);
    if (u < 0x20 || u == 0x7f) {
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 15];
    } else {
      out += token[i];
    }
  }
  if (token.size() > kShown) out += "...";
  out += "'";
  return out;
}

std::string hex_byte(char c) {
  const auto u = static_cast<unsigned char>(c);
  return std::string("0x") + kHex[u >> 4] + kHex[u & 15];
}

TextPosition position_of(std::string_view text, std::size_t offset) {
  if (offset > text.size()) offset = text.size();
  TextPosition where;
  std::size_t line_start = 0;
  // memchr from line to line: positions are computed for errors only, and texts can be large.
  for (std::size_t p = 0; p < offset;) {
    const void* nl = std::memchr(text.data() + p, '\n', offset - p);
    if (!nl) break;
    ++where.line;
    p = static_cast<std::size_t>(static_cast<const char*>(nl) - text.data()) + 1;
    line_start = p;
  }
  where.column = static_cast<long long>(offset - line_start) + 1;
  return where;
}

Error error_at(std::string_view file_name, long long line, long long column,
               const std::string& what) {
  return make_error(ErrorCode::kInvalidInput, std::string(file_name) + ":" + std::to_string(line) +
                                                  ":" + std::to_string(column) + ": " + what);
}

}  // namespace mocarc::io::text
