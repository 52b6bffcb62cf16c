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
  EXPECT_FALSE(TargetSpec::parse_options("1", "4").ok());
  EXPECT_FALSE(TargetSpec::parse_options("x", "").ok());
}

}  // namespace
}  // namespace mocarc::service
