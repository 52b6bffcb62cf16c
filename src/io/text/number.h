// Number parsing for the text readers (private to io/): what real motion files write ("-1.5",
// ".5", "+2", "1.2e-05", "3E+2"), exactly as std::from_chars would, within ReadLimits.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <system_error>

#include "io/motion_file.h"

namespace mocarc::io::text {

enum class NumberStatus {
  kOk,
  kMalformed,
  kNotFinite,   // nan, inf
  kOverflow,    // beyond what a double holds ("1e999")
  kOutOfRange,  // a double, but |value| > ReadLimits::kMaxAbsValue
};

inline bool is_separator(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

// Clinger's fast path for the common "[-]digits[.digits]" with at most 15 digits: the digits
// form an integer m < 10^15 < 2^53 and 10^k (k <= 15) is exact, so m / 10^k is one correctly
// rounded IEEE division, the same double std::from_chars returns. Anything else (exponents,
// long mantissas, junk) returns false and goes to std::from_chars.
inline bool parse_plain_decimal(const char* first, const char* end, double& value,
                                const char** last_out) {
  static constexpr double kPow10[] = {1e0, 1e1, 1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                      1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15};
  const char* p = first;
  const bool negative = p < end && *p == '-';
  if (negative) ++p;
  std::uint64_t mantissa = 0;
  int digits = 0;
  int fraction_digits = 0;
  while (p < end && static_cast<unsigned>(*p - '0') < 10 && digits <= 15) {
    mantissa = mantissa * 10 + static_cast<unsigned>(*p - '0');
    ++p;
    ++digits;
  }
  if (p < end && *p == '.') {
    ++p;
    while (p < end && static_cast<unsigned>(*p - '0') < 10 && digits <= 15) {
      mantissa = mantissa * 10 + static_cast<unsigned>(*p - '0');
      ++p;
      ++digits;
      ++fraction_digits;
    }
  }
  if (digits == 0 || digits > 15 || (p < end && !is_separator(*p))) return false;
  const double magnitude = static_cast<double>(mantissa) / kPow10[fraction_digits];
  value = negative ? -magnitude : magnitude;
  *last_out = p;
  return true;
}

// Parses the number that starts at `first`; `*last_out` is where it stops (callers check that a
// separator follows). Rejects NaN, infinities and |value| > ReadLimits::kMaxAbsValue. An underflow
// ("1e-400") is the nearest double, as strtod gives it.
inline NumberStatus parse_number(const char* first, const char* end, double& value,
                                 const char** last_out) {
  if (parse_plain_decimal(first, end, value, last_out)) {
    return std::abs(value) > ReadLimits::kMaxAbsValue ? NumberStatus::kOutOfRange
                                                      : NumberStatus::kOk;
  }
  const char* p = first;
  if (p < end && *p == '+') {
    ++p;  // std::from_chars takes no '+'; a second sign after it is malformed
    if (p < end && (*p == '+' || *p == '-')) {
      *last_out = p;
      return NumberStatus::kMalformed;
    }
  }
  auto [last, ec] = std::from_chars(p, end, value);
  *last_out = last;
  if (ec == std::errc::invalid_argument) return NumberStatus::kMalformed;
  if (ec == std::errc::result_out_of_range) {
    // Overflow or underflow; strtod tells them apart (an underflow to about 0 is harmless).
    char buffer[128];
    const std::size_t n = static_cast<std::size_t>(last - first);
    if (n >= sizeof(buffer)) return NumberStatus::kOverflow;
    std::memcpy(buffer, first, n);
    buffer[n] = '\0';
    value = std::strtod(buffer, nullptr);
    if (!std::isfinite(value)) return NumberStatus::kOverflow;
  }
  if (!std::isfinite(value)) return NumberStatus::kNotFinite;
  if (std::abs(value) > ReadLimits::kMaxAbsValue) return NumberStatus::kOutOfRange;
  return NumberStatus::kOk;
}

}  // namespace mocarc::io::text
