// The base of the line-oriented readers (ASF, AMC): the file name for messages, the line cursor,
// the checks every such reader applies to a whole text, and numbers as whole tokens.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.h"
#include "io/text/line_cursor.h"

namespace mocarc::io::text {

// ASCII lower case, for keywords that the Acclaim formats write in either case.
std::string lowercase(std::string_view s);

class LineParser {
 protected:
  LineParser(std::string_view text, std::string_view file_name)
      : text_(text), file_(file_name), lines_(text) {}

  Error fail_at(long long line, long long column, const std::string& what) const;
  // At `column` of the line of the last peek().
  Error fail(long long column, const std::string& what) const {
    return fail_at(lines_.line_number(), column, what);
  }
  Error fail(const Token& token, const std::string& what) const { return fail(token.column, what); }

  // Empty text, binary bytes (a NUL), oversize: rejected before any parsing. `what` names the
  // format ("ASF").
  Status check_text(std::string_view what) const;

  // A whole token as a finite number no larger in magnitude than ReadLimits::kMaxAbsValue
  // (text/number.h: a leading '+', exponents of any width such as 1.2e-005).
  Status number(const Token& token, double& out) const;

  // `count` numbers from tokens [first, first + count) of `line`, which must hold exactly that.
  Status numbers(const std::vector<Token>& line, std::size_t first, std::size_t count,
                 double* out) const;

  std::string_view text_;
  std::string_view file_;
  LineCursor lines_;
};

}  // namespace mocarc::io::text
