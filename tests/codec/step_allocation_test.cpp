#include "codec/step_allocation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "support/test_support.h"

#include "io/bvh_reader.h"
#include "motion/metrics.h"
#include "motion/pose_channels.h"

namespace mocarc::codec {
namespace {

using motion::ChannelType;
using C = motion::ChannelType;

// root (6) -> a -> b -> End Site, straight up the Y axis: 10 + 5 + 2.
motion::Skeleton chain() {
  motion::Skeleton s;
  s.joints.push_back(
      {"root",
       -1,
       {0, 0, 0},
       {C::kXposition, C::kYposition, C::kZposition, C::kZrotation, C::kYrotation, C::kXrotation},
       std::nullopt});
  s.joints.push_back(
      {"a", 0, {0, 10, 0}, {C::kZrotation, C::kYrotation, C::kXrotation}, std::nullopt});
  s.joints.push_back(
      {"b", 1, {0, 5, 0}, {C::kZrotation, C::kYrotation, C::kXrotation}, Eigen::Vector3d(0, 2, 0)});
  return s;
}

// A branchy skeleton: partial rotation channels, a translated descendant ("slider"), a leaf
// without End Site whose rotation moves nothing ("tail").
motion::Skeleton branchy() {
  motion::Skeleton s;
  s.joints.push_back(
      {"root",
       -1,
       {0, 0, 0},
       {C::kXposition, C::kYposition, C::kZposition, C::kZrotation, C::kYrotation, C::kXrotation},
       std::nullopt});
  s.joints.push_back(
      {"spine", 0, {0, 10, 0}, {C::kZrotation, C::kYrotation, C::kXrotation}, std::nullopt});
  s.joints.push_back({"neck",
                      1,
                      {0, 8, 0},
                      {C::kXrotation, C::kYrotation, C::kZrotation},
                      Eigen::Vector3d(0, 3, 0)});
  s.joints.push_back({"arm", 1, {4, 6, 0}, {C::kYrotation, C::kZrotation}, std::nullopt});
  s.joints.push_back({"slider",
                      3,
                      {5, 0, 0},
                      {C::kXposition, C::kZposition, C::kXrotation},
                      Eigen::Vector3d(2, 0, 0)});
  s.joints.push_back(
      {"leg", 0, {2, -1, 0}, {C::kZrotation, C::kXrotation, C::kYrotation}, std::nullopt});
  s.joints.push_back({"knee", 5, {0, -9, 0}, {C::kXrotation}, Eigen::Vector3d(0, -9, 1)});
  s.joints.push_back(
      {"tail", 0, {0, 0, -1}, {C::kZrotation, C::kXrotation, C::kYrotation}, std::nullopt});
  return s;
}

std::vector<double> smooth_rows(const motion::Skeleton& s, std::size_t frames, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<ChannelType> types;
  for (const motion::Joint& j : s.joints)
    types.insert(types.end(), j.channels.begin(), j.channels.end());
  std::vector<double> rows(frames * types.size());
  for (std::size_t c = 0; c < types.size(); ++c) {
    const double amplitude = motion::is_rotation(types[c]) ? 20 + 60 * u(rng) : 1 + 3 * u(rng);
    const double w = 0.02 + 0.1 * u(rng), phase = 6.28 * u(rng), bias = 10 * (u(rng) - 0.5);
    for (std::size_t f = 0; f < frames; ++f) {
      rows[f * types.size() + c] = bias + amplitude * std::sin(w * f + phase);
    }
  }
  return rows;
}

TEST(RotationReach, IsTheDistanceToTheFarthestPointBelow) {
  const motion::Skeleton s = chain();
  const std::vector<double> straight(s.channel_count(), 0.0);
  const motion::Clip clip = motion::clip_from_rows(s, 1.0 / 30, straight, 1);
  const std::vector<double> reach = rotation_reach(s, clip);
  ASSERT_EQ(reach.size(), 3u);
  EXPECT_NEAR(reach[0], 17.0, 1e-12);
  EXPECT_NEAR(reach[1], 7.0, 1e-12);
  EXPECT_NEAR(reach[2], 2.0, 1e-12);
}

TEST(RotationReach, UsesTheActualPoseOfEveryFrame) {
  const motion::Skeleton s = chain();
  std::vector<double> bent(s.channel_count(), 0.0);
  bent[6] = 90.0;  // a's Zrotation: b at (-5, 10, 0), its End Site at (-7, 10, 0)
  const motion::Clip clip = motion::clip_from_rows(s, 1.0 / 30, bent, 1);
  const std::vector<double> reach = rotation_reach(s, clip);
  EXPECT_NEAR(reach[0], std::sqrt(149.0), 1e-9);
  EXPECT_NEAR(reach[1], 7.0, 1e-9);
  // Without frames, the summed bone lengths bound every pose.
  const std::vector<double> rest = rotation_reach(s, motion::clip_from_rows(s, 1.0 / 30, {}, 0));
  EXPECT_NEAR(rest[0], 17.0, 1e-12);
}

TEST(RotationReach, FollowsTranslatedDescendants) {
  const motion::Skeleton s = branchy();
  std::vector<double> rows(2 * s.channel_count(), 0.0);
  const int slider_x = 6 + 3 + 3 + 2;  // root, spine, neck, arm channels come first
  rows[slider_x] = 5.0;
  rows[s.channel_count() + slider_x] = 40.0;  // frame 1: slider 40 units out along X
  const motion::Clip clip = motion::clip_from_rows(s, 1.0 / 30, rows, 2);
  const std::vector<double> reach = rotation_reach(s, clip);
  EXPECT_NEAR(reach[3], 42.0, 1e-9);  // arm -> slider End Site, frame 1
  EXPECT_EQ(reach[7], 0.0);           // tail moves nothing
}

TEST(ToleranceSteps, FreeRotationsAreNotScaledAndPositionsAlwaysAre) {
  const motion::Skeleton s = branchy();
  const motion::Clip clip = motion::clip_from_rows(s, 1.0 / 30, smooth_rows(s, 50, 1), 50);
  const ChannelSteps steps = tolerance_steps(s, clip, 0.1);
  ASSERT_EQ(steps.step.size(), static_cast<std::size_t>(s.channel_count()));
  const int tail_first = s.channel_count() - 3;
  for (int c = 0; c < s.channel_count(); ++c) {
    EXPECT_GT(steps.step[c], 0.0);
    EXPECT_EQ(steps.scalable[c], c < tail_first) << c;
  }
  EXPECT_EQ(steps.step[tail_first], kFreeRotationStepDeg);
  // Steps scale linearly with the tolerance.
  const ChannelSteps coarse = tolerance_steps(s, clip, 1.0);
  EXPECT_NEAR(coarse.step[0], 10.0 * steps.step[0], 1e-12);
  EXPECT_NEAR(coarse.step[4], 10.0 * steps.step[4], 1e-12);
}

// The bound is a bound: any channel errors within half a step (random signs, or all one sign)
// keep every point of every frame within the tolerance.
TEST(ToleranceSteps, WorstCasePerturbationsStayWithinTheTolerance) {
  for (const motion::Skeleton& s : {chain(), branchy()}) {
    const std::size_t frames = 120;
    const std::vector<double> rows = smooth_rows(s, frames, 3);
    const motion::Clip clip = motion::clip_from_rows(s, 1.0 / 120, rows, frames);
    const motion::PoseChannels pose(s);
    const std::vector<double> source = pose.all_rows(clip);
    for (double tolerance : {0.01, 0.1, 1.0}) {
      const ChannelSteps steps = tolerance_steps(s, clip, tolerance);
      std::mt19937 rng(11);
      double worst = 0.0;
      for (int trial = 0; trial < 6; ++trial) {
        std::vector<double> perturbed = source;
        for (std::size_t i = 0; i < perturbed.size(); ++i) {
          const std::size_t c = i % s.channel_count();
          const double sign = trial == 0 ? 1.0 : trial == 1 ? -1.0 : (rng() & 1 ? 1.0 : -1.0);
          // Free channels may err by anything: they move no point.
          perturbed[i] += steps.scalable[c] ? sign * steps.step[c] / 2 : sign * 45.0;
        }
        const motion::Clip decoded =
            motion::clip_from_rows(s, clip.frame_time_s, perturbed, frames);
        const motion::ErrorStats e = motion::measure_error(s, clip, decoded);
        EXPECT_LE(e.max_err, tolerance) << "tolerance " << tolerance << " trial " << trial;
        worst = std::max(worst, e.max_err);
      }
      // ... and it is not absurdly loose either (the rate search recovers the rest).
      EXPECT_GT(worst, tolerance / 20) << "tolerance " << tolerance;
    }
  }
}

// On a real clip: rounding every channel at the bound's steps meets the tolerance; the printed
// share of the budget used shows how pessimistic the bound is (the rate search recovers it).
TEST(ToleranceSteps, RoundingAtTheBoundMeetsTheToleranceOn0201) {
  Result<io::MotionFile> file = io::read_bvh_file(test::data_file("02_01.bvh").string());
  ASSERT_TRUE(file.ok()) << file.error().message;
  const motion::Skeleton& s = file->skeleton;
  const motion::PoseChannels pose(s);
  std::vector<double> rows = pose.all_rows(file->clip);
  for (double tolerance : {0.01, 1.0}) {
    const ChannelSteps steps = tolerance_steps(s, file->clip, tolerance);
    std::vector<double> rounded = rows;
    for (std::size_t i = 0; i < rounded.size(); ++i) {
      const double step = steps.step[i % s.channel_count()];
      rounded[i] = std::nearbyint(rounded[i] / step) * step;
    }
    const motion::Clip decoded =
        motion::clip_from_rows(s, file->clip.frame_time_s, rounded, file->clip.frame_count);
    const motion::ErrorStats e = motion::measure_error(s, file->clip, decoded);
    EXPECT_LE(e.max_err, tolerance);
    std::printf("[ figures  ] 02_01 bound steps at T=%g: max_err %.3g (%.0f%% of T)\n", tolerance,
                e.max_err, 100 * e.max_err / tolerance);
  }
}

TEST(ToleranceSteps, ZeroLengthSkeletonGivesFreeRotations) {
  motion::Skeleton s = chain();
  for (motion::Joint& j : s.joints) {
    j.offset.setZero();
    if (j.end_site) j.end_site->setZero();
  }
  const motion::Clip clip = motion::clip_from_rows(s, 1.0 / 30, smooth_rows(s, 10, 5), 10);
  const ChannelSteps steps = tolerance_steps(s, clip, 0.5);
  for (int c = 0; c < 3; ++c) EXPECT_TRUE(steps.scalable[c]);
  for (int c = 3; c < s.channel_count(); ++c) EXPECT_FALSE(steps.scalable[c]);
  // Only the root translation counts: sqrt(3) * p / 2 = 0.5.
  EXPECT_NEAR(steps.step[0], 1.0 / std::sqrt(3.0), 1e-12);
}

}  // namespace
}  // namespace mocarc::codec
