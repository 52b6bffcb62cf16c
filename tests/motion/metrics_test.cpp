#include "motion/metrics.h"

#include <gtest/gtest.h>

#include "motion/pose_channels.h"
#include "test_skeletons.h"

namespace mocarc::motion {
namespace {

Clip moving_clip(const Skeleton& s, double shift) {
  std::vector<double> rows;
  for (int f = 0; f < 20; ++f) {
    for (int c = 0; c < s.channel_count(); ++c) rows.push_back(c == 0 ? f + shift : 0.0);
  }
  return clip_from_rows(s, 0.1, rows, 20);
}

TEST(Metrics, IdenticalClipsHaveNoError) {
  const Skeleton s = testing::small_skeleton();
  const Clip a = moving_clip(s, 0.0);
  const ErrorStats e = measure_error(s, a, a);
  EXPECT_EQ(e.max_err, 0.0);
  EXPECT_EQ(e.mean_err, 0.0);
  EXPECT_EQ(e.d, 0.0);
}

TEST(Metrics, TranslationShiftGivesKnownErrorAndDistortion) {
  const Skeleton s = testing::small_skeleton();
  const Clip a = moving_clip(s, 0.0);
  const Clip b = moving_clip(s, 0.5);
  const ErrorStats e = measure_error(s, a, b);
  // Joints move with the root except the hand, whose X position channel is absolute (0 here).
  EXPECT_NEAR(e.max_err, 0.5, 1e-12);
  // ||A - A'||_F: 5 of 6 points shifted 0.5 in 20 frames; ||A - E(A)||_F: 5 points sweep
  // x = 0..19 about their mean (variance of 0..19 is 33.25 per frame).
  const double expected_d = 100.0 * std::sqrt(5 * 20 * 0.25) / std::sqrt(5 * 20 * 33.25);
  EXPECT_NEAR(e.d, expected_d, 1e-9);
}

}  // namespace
}  // namespace mocarc::motion
