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

// A turn of the head about its own bone (its local y, along which its End Site lies) moves no
// joint and no End Site, but ACL's shell points along its local x and z by the chord 2 S sin(a/2).
TEST(Metrics, ShellMetricSeesATurnThatMovesNoPoint) {
  const Skeleton s = testing::small_skeleton();
  const Clip a = moving_clip(s, 0.0);
  Clip b = a;
  const double angle = 0.2, shell = 3.0;
  for (std::size_t f = 0; f < b.frame_count; ++f) {
    b.frame_rotations(f)[2] = b.frame_rotations(f)[2] * Eigen::Quaterniond(Eigen::AngleAxisd(
                                                            angle, Eigen::Vector3d::UnitY()));
  }
  const ErrorStats joints = measure_error(s, a, b);
  EXPECT_LT(joints.max_err, 1e-12);
  EXPECT_EQ(joints.shell_distance, 0.0);
  EXPECT_EQ(joints.metric_max_err, joints.max_err);
  const ErrorStats on_shell = measure_error(s, a, b, shell);
  EXPECT_EQ(on_shell.shell_distance, shell);
  EXPECT_EQ(on_shell.max_err, joints.max_err);  // the joint figures stay as they were
  EXPECT_NEAR(on_shell.metric_max_err, 2.0 * shell * std::sin(angle / 2.0), 1e-12);
  EXPECT_EQ(measure_error(s, a, a, shell).metric_max_err, 0.0);
}

// A translation of the whole clip moves every shell point by as much as every joint.
TEST(Metrics, ShellMetricOfATranslationIsTheShift) {
  const Skeleton s = testing::small_skeleton();
  const Clip a = moving_clip(s, 0.0);
  const Clip b = moving_clip(s, 0.5);
  const ErrorStats e = measure_error(s, a, b, 3.0);
  EXPECT_NEAR(e.metric_max_err, 0.5, 1e-12);
}

}  // namespace
}  // namespace mocarc::motion
