#include "codec/error_target.h"

#include <gtest/gtest.h>

#include <limits>

namespace mocarc::codec {
namespace {

ErrorTarget tolerance(double v) { return {ErrorTargetKind::kTolerance, v}; }
ErrorTarget distortion(double v) { return {ErrorTargetKind::kDistortion, v}; }

TEST(ErrorTarget, AcceptsPositiveFiniteValues) {
  EXPECT_TRUE(ErrorTarget{}.validate().ok());
  EXPECT_TRUE(tolerance(1e-6).validate().ok());
  EXPECT_TRUE(tolerance(1e6).validate().ok());
  EXPECT_TRUE(distortion(5).validate().ok());
  EXPECT_TRUE(distortion(100).validate().ok());
}

TEST(ErrorTarget, RejectsZeroNegativeAndNonFinite) {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (double v : {0.0, -0.0, -1.0, inf, -inf, nan}) {
    for (ErrorTarget t : {tolerance(v), distortion(v)}) {
      const Status s = t.validate();
      ASSERT_FALSE(s.ok()) << t.kind_name() << " " << v;
      EXPECT_EQ(s.error().code, ErrorCode::kUsage);
    }
  }
  EXPECT_EQ(tolerance(-2).validate().error().message,
            "tolerance must be a finite number greater than 0, got -2");
}

TEST(ErrorTarget, RejectsDistortionAbove100) {
  const Status s = distortion(100.5).validate();
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kUsage);
  EXPECT_EQ(s.error().message, "distortion must be at most 100 (percent), got 100.5");
  EXPECT_TRUE(tolerance(100.5).validate().ok());  // a tolerance is a length: no such cap
}

TEST(ErrorTarget, DescribesItselfShortly) {
  EXPECT_EQ(tolerance(0.01).describe(), "tolerance 0.01");
  EXPECT_EQ(distortion(5).describe(), "d 5");
  EXPECT_EQ(distortion(0.25).describe(), "d 0.25");
  EXPECT_EQ(tolerance(1e-7).describe(), "tolerance 1e-07");
  EXPECT_STREQ(tolerance(1).kind_name(), "tolerance");
  EXPECT_STREQ(distortion(1).kind_name(), "distortion");
}

TEST(ErrorTarget, AShellAndAToleranceBesideADistortion) {
  ErrorTarget shell = tolerance(0.5);
  shell.shell_distance = 3;
  EXPECT_TRUE(shell.validate().ok());
  EXPECT_EQ(shell.describe(), "tolerance 0.5 shell 3");
  EXPECT_EQ(shell.frame_tolerance(), 0.5);
  ErrorTarget both = distortion(5);
  both.tolerance_cap = 0.5;
  both.shell_distance = 3;
  EXPECT_TRUE(both.validate().ok());
  EXPECT_EQ(both.describe(), "d 5 and tolerance 0.5 shell 3");
  EXPECT_EQ(both.frame_tolerance(), 0.5);
  EXPECT_EQ(distortion(5).frame_tolerance(), 0.0);
  // Each part is checked on its own.
  motion::ErrorStats s;
  s.d = 4;
  s.metric_max_err = 0.4;
  EXPECT_TRUE(both.met_by(s));
  s.metric_max_err = 0.6;
  EXPECT_FALSE(both.met_by(s));
  EXPECT_TRUE(distortion(5).met_by(s));
  s.metric_max_err = 0.4;
  s.d = 6;
  EXPECT_FALSE(both.met_by(s));
  EXPECT_TRUE(shell.met_by(s));
  // A negative shell, or a cap on a tolerance, is a usage error.
  shell.shell_distance = -1;
  EXPECT_EQ(shell.validate().error().code, ErrorCode::kUsage);
  ErrorTarget capped_tolerance = tolerance(1);
  capped_tolerance.tolerance_cap = 0.5;
  EXPECT_EQ(capped_tolerance.validate().error().code, ErrorCode::kUsage);
}

}  // namespace
}  // namespace mocarc::codec
