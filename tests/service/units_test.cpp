#include "service/units.h"

#include <gtest/gtest.h>

namespace mocarc::service {
namespace {

TEST(Units, CentimetresPerUnit) {
  EXPECT_EQ(*centimetres_per_unit("cm"), 1.0);
  EXPECT_EQ(*centimetres_per_unit("mm"), 0.1);
  EXPECT_EQ(*centimetres_per_unit("m"), 100.0);
  EXPECT_EQ(*centimetres_per_unit("in"), 2.54);
  EXPECT_NEAR(*centimetres_per_unit("cmu"), 5.6444, 1e-4);
  EXPECT_FALSE(centimetres_per_unit("furlong"));
}

TEST(Units, ToleranceWithUnitResolvesToSourceUnits) {
  auto t = TargetSpec::parse_tolerance("1cm");
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->unit, "cm");
  auto cmu = t->resolve("cmu");
  ASSERT_TRUE(cmu.ok());
  EXPECT_NEAR(cmu->value, 0.45 / 2.54, 1e-12);  // the brief's 0.177 CMU units
  auto mm = t->resolve("mm");
  ASSERT_TRUE(mm.ok());
  EXPECT_NEAR(mm->value, 10.0, 1e-12);
  auto undeclared = t->resolve("");
  ASSERT_FALSE(undeclared.ok());
  EXPECT_EQ(undeclared.error().code, ErrorCode::kUsage);
}

TEST(Units, PlainToleranceIsInSourceUnits) {
  auto t = TargetSpec::parse_tolerance("0.25");
  ASSERT_TRUE(t.ok());
  auto r = t->resolve("mm");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->value, 0.25);
  EXPECT_EQ(r->kind, codec::ErrorTargetKind::kTolerance);
}

TEST(Units, RejectsBadTargets) {
  for (const char* bad : {"", "-1", "0", "abc", "1parsec", "nan", "inf"}) {
    auto t = TargetSpec::parse_tolerance(bad);
    EXPECT_FALSE(t.ok()) << bad;
    if (!t.ok()) {
      EXPECT_EQ(t.error().code, ErrorCode::kUsage);
    }
  }
  EXPECT_FALSE(TargetSpec::parse_distortion("101").ok());
  EXPECT_FALSE(TargetSpec::parse_distortion("5cm").ok());
  auto d = TargetSpec::parse_distortion("5");
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->kind, codec::ErrorTargetKind::kDistortion);
}

}  // namespace
}  // namespace mocarc::service

namespace mocarc::service {
namespace {

TEST(Units, ParseOptionsPicksTheGivenTargetOrTheDefault) {
  auto none = TargetSpec::parse_options("", "");
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->kind, default_target().kind);
  EXPECT_EQ(none->value, default_target().value);
  auto d = TargetSpec::parse_options("", "4");
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->kind, codec::ErrorTargetKind::kDistortion);
  EXPECT_FALSE(TargetSpec::parse_options("x", "").ok());
  EXPECT_FALSE(TargetSpec::parse_options("1", "x").ok());
}

TEST(Units, BothTargetsHoldTogether) {
  auto both = TargetSpec::parse_options("1cm", "5");
  ASSERT_TRUE(both.ok());
  auto t = both->resolve("mm");
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->kind, codec::ErrorTargetKind::kDistortion);
  EXPECT_EQ(t->value, 5.0);
  EXPECT_NEAR(t->tolerance_cap, 10.0, 1e-12);
  EXPECT_NEAR(t->frame_tolerance(), 10.0, 1e-12);
  EXPECT_NEAR(t->shell_distance, 30.0, 1e-12);
  // A distortion alone holds no frame and so has no metric.
  auto d = TargetSpec::parse_options("", "5")->resolve("cm");
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->tolerance_cap, 0.0);
  EXPECT_EQ(d->shell_distance, 0.0);
  EXPECT_EQ(d->frame_tolerance(), 0.0);
}

TEST(Units, ShellDistanceIsAclsWhereTheUnitsAreKnown) {
  auto tolerance = TargetSpec::parse_options("1cm", "");
  ASSERT_TRUE(tolerance.ok());
  EXPECT_NEAR(tolerance->resolve("cm")->shell_distance, 3.0, 1e-12);
  EXPECT_NEAR(tolerance->resolve("cmu")->shell_distance, 3.0 * 0.45 / 2.54, 1e-12);
  // Units unknown: a plain tolerance holds joint positions.
  EXPECT_EQ(TargetSpec::parse_options("0.5", "")->resolve("")->shell_distance, 0.0);
  // Given: 0 is the joint bound; a plain number is in source units; a unit needs --units.
  EXPECT_EQ(TargetSpec::parse_options("1cm", "", "0")->resolve("cm")->shell_distance, 0.0);
  EXPECT_EQ(TargetSpec::parse_options("0.5", "", "2")->resolve("")->shell_distance, 2.0);
  EXPECT_NEAR(TargetSpec::parse_options("0.5", "", "3cm")->resolve("mm")->shell_distance, 30.0,
              1e-12);
  auto undeclared = TargetSpec::parse_options("0.5", "", "3cm")->resolve("");
  ASSERT_FALSE(undeclared.ok());
  EXPECT_EQ(undeclared.error().code, ErrorCode::kUsage);
  for (const char* bad : {"-1", "x", "3parsec", "nan"}) {
    auto t = TargetSpec::parse_options("1", "", bad);
    EXPECT_FALSE(t.ok()) << bad;
    if (!t.ok()) {
      EXPECT_EQ(t.error().code, ErrorCode::kUsage) << bad;
    }
  }
}

TEST(Units, TheDefaultIsAclsWhereTheUnitsAreKnown) {
  auto none = TargetSpec::parse_options("", "");
  ASSERT_TRUE(none.ok());
  auto source = none->resolve("");
  ASSERT_TRUE(source.ok());
  EXPECT_EQ(source->value, 0.01);
  EXPECT_EQ(source->shell_distance, 0.0);
  auto mm = none->resolve("mm");
  ASSERT_TRUE(mm.ok());
  EXPECT_NEAR(mm->value, kDefaultShellToleranceCm * 10.0, 1e-12);
  EXPECT_NEAR(mm->shell_distance, kDefaultShellCm * 10.0, 1e-12);
  // An explicit 0.01 is 0.01 source units.
  EXPECT_EQ(TargetSpec::parse_options("0.01", "")->resolve("mm")->value, 0.01);
}

}  // namespace
}  // namespace mocarc::service
