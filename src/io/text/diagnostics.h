// What the text readers' messages share: where ("FILE:LINE:COL: what is wrong") and how a token
// is shown (one quoting rule for every reader).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "core/error.h"

namespace mocarc::io::text {

// A token as messages show it: in single quotes, control bytes (below 0x20, and 0x7f) escaped as
// \xNN, cut after 40 bytes with "..." so that a message stays one readable line.
std::string quoted(std::string_view token);

// "0x1f": a byte named in a message.
std::string hex_byte(char c);

// 1-based line and byte column.
struct TextPosition {
  long long line = 1;
  long long column = 1;
};

// The position of byte `offset` of `text` (LF ends a line; the CR of CRLF is a byte of its line).
TextPosition position_of(std::string_view text, std::size_t offset);

// kInvalidInput with "FILE:LINE:COL: what".
Error error_at(std::string_view file_name, long long line, long long column,
               const std::string& what);
inline Error error_at(std::string_view file_name, TextPosition where, const std::string& what) {
  return error_at(file_name, where.line, where.column, what);
}

}  // namespace mocarc::io::text
