#include "io/text/number.h"

#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <string_view>

namespace mocarc::io {
namespace {

text::NumberStatus status_of(std::string_view s, double& value) {
  const char* last = nullptr;
  return text::parse_number(s.data(), s.data() + s.size(), value, &last);
}

TEST(TextNumber, PlainDecimalFastPathMatchesFromChars) {
  std::mt19937_64 rng(12345);
  std::uniform_int_distribution<int> digit_count(1, 17), point_at(0, 17), sign(0, 1), digit(0, 9);
  for (int i = 0; i < 200000; ++i) {
    std::string s = sign(rng) ? "-" : "";
    const int n = digit_count(rng), point = point_at(rng);
    for (int d = 0; d < n; ++d) {
      if (d == point) s += '.';
      s += static_cast<char>('0' + digit(rng));
    }
    s += ' ';
    double fast = 0.0, reference = 0.0;
    const char* last = nullptr;
    const text::NumberStatus status =
        text::parse_number(s.data(), s.data() + s.size(), fast, &last);
    const auto ref = std::from_chars(s.data(), s.data() + s.size(), reference);
    if (std::abs(reference) > ReadLimits::kMaxAbsValue) {
      EXPECT_EQ(status, text::NumberStatus::kOutOfRange) << s;
      continue;
    }
    ASSERT_EQ(status, text::NumberStatus::kOk) << s;
    ASSERT_EQ(last, ref.ptr) << s;
    ASSERT_EQ(std::memcmp(&fast, &reference, sizeof(double)), 0)
        << s << " " << fast << " " << reference;
  }
}

TEST(TextNumber, TellsOverflowFromValuesOverTheCap) {
  double value = 0.0;
  EXPECT_EQ(status_of("1e999", value), text::NumberStatus::kOverflow);
  EXPECT_EQ(status_of("-1e999", value), text::NumberStatus::kOverflow);
  EXPECT_EQ(status_of("2e9", value), text::NumberStatus::kOutOfRange);
  EXPECT_EQ(status_of("-1e10", value), text::NumberStatus::kOutOfRange);
  EXPECT_EQ(status_of("inf", value), text::NumberStatus::kNotFinite);
  EXPECT_EQ(status_of("nan", value), text::NumberStatus::kNotFinite);
}

TEST(TextNumber, AnUnderflowIsTheNearestDouble) {
  double value = 1.0;
  EXPECT_EQ(status_of("1e-400", value), text::NumberStatus::kOk);
  EXPECT_EQ(value, 0.0);
}

TEST(TextNumber, TakesALeadingPlusButNotTwoSigns) {
  double value = 0.0;
  EXPECT_EQ(status_of("+2.5", value), text::NumberStatus::kOk);
  EXPECT_EQ(value, 2.5);
  EXPECT_EQ(status_of("+-2", value), text::NumberStatus::kMalformed);
  EXPECT_EQ(status_of("++2", value), text::NumberStatus::kMalformed);
  EXPECT_EQ(status_of("+", value), text::NumberStatus::kMalformed);
}

}  // namespace
}  // namespace mocarc::io
