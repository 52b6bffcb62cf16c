#include "io/text/line_parser.h"

#include "io/motion_file.h"
#include "io/text/diagnostics.h"
#include "io/text/number.h"

namespace mocarc::io::text {

std::string lowercase(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return out;
}

Error LineParser::fail_at(long long line, long long column, const std::string& what) const {
  return error_at(file_, line, column, what);
}

Status LineParser::check_text(std::string_view what) const {
  if (text_.size() > ReadLimits::kMaxFileBytes) {
    return fail_at(1, 1,
                   std::string(what) + " file is larger than the cap of " +
                       std::to_string(ReadLimits::kMaxFileBytes) + " bytes");
  }
  if (text_.find_first_not_of(" \t\r\n\v\f") == std::string_view::npos) {
    return fail_at(1, 1, "empty " + std::string(what) + " file");
  }
  const std::size_t nul = text_.find('\0');
  if (nul != std::string_view::npos) {
    return error_at(file_, position_of(text_, nul),
                    "binary data (a NUL byte) in an " + std::string(what) + " file");
  }
  return Status::success();
}

Status LineParser::number(const Token& token, double& out) const {
  const char* end = token.text.data() + token.text.size();
  const char* last = nullptr;
  const NumberStatus status = parse_number(token.text.data(), end, out, &last);
  if (status == NumberStatus::kOverflow) {
    return fail(token, "number " + quoted(token.text) + " is out of range");
  }
  if (status == NumberStatus::kMalformed || last != end) {
    return fail(token, "malformed number " + quoted(token.text));
  }
  if (status == NumberStatus::kNotFinite) {
    return fail(token, quoted(token.text) + " is not a finite number");
  }
  if (status == NumberStatus::kOutOfRange) {
    return fail(token, "value " + quoted(token.text) + " is out of range (magnitude over " +
                           std::to_string(static_cast<long long>(ReadLimits::kMaxAbsValue)) + ")");
  }
  return Status::success();
}

Status LineParser::numbers(const std::vector<Token>& line, std::size_t first, std::size_t count,
                           double* out) const {
  const std::size_t found = line.size() - first;
  if (found != count) {
    const Token& where = found > count ? line[first + count] : line[0];
    return fail(where, quoted(line[0].text) + " expects " + std::to_string(count) +
                           (count == 1 ? " value" : " values") + ", found " +
                           std::to_string(found));
  }
  for (std::size_t i = 0; i < count; ++i) MOCARC_RETURN_IF_ERROR(number(line[first + i], out[i]));
  return Status::success();
}

}  // namespace mocarc::io::text
