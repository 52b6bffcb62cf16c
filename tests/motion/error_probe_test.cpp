#include "motion/error_probe.h"

#include <gtest/gtest.h>

#include <random>

#include "motion/pose_channels.h"
#include "test_skeletons.h"

namespace mocarc::motion {
namespace {

// Every channel moves: a smooth sweep with a per-channel phase.
Clip swinging_clip(const Skeleton& s, int frames, double amplitude) {
  std::vector<double> rows;
  for (int f = 0; f < frames; ++f) {
    for (int c = 0; c < s.channel_count(); ++c) rows.push_back(amplitude * std::sin(0.1 * f + c));
  }
  return clip_from_rows(s, 1.0 / 30, rows, frames);
}

std::vector<Eigen::Quaterniond> jittered(const Clip& clip, int joint, double radians,
                                         std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, radians);
  std::vector<Eigen::Quaterniond> out;
  for (std::size_t f = 0; f < clip.frame_count; ++f) {
    const Eigen::Vector3d axis(noise(rng), noise(rng), noise(rng));
    const Eigen::Quaterniond delta(Eigen::AngleAxisd(axis.norm(), axis.normalized()));
    out.push_back(clip.frame_rotations(f)[joint] * delta);
  }
  return out;
}

Clip with_rotations(Clip clip, int joint, const std::vector<Eigen::Quaterniond>& rotations) {
  for (std::size_t f = 0; f < clip.frame_count; ++f) clip.frame_rotations(f)[joint] = rotations[f];
  return clip;
}

TEST(ErrorProbe, StartsAtTheMetersMaxError) {
  const Skeleton s = testing::small_skeleton();
  const Clip original = swinging_clip(s, 40, 20.0);
  std::mt19937 rng(1);
  const Clip decoded = with_rotations(original, 1, jittered(original, 1, 0.01, rng));
  const ErrorMeter meter(s, original);
  const ErrorProbe probe(s, meter, decoded);
  EXPECT_GT(probe.max_err(), 0.0);
  EXPECT_EQ(probe.max_err(), meter.measure(decoded).max_err);
}

TEST(ErrorProbe, WithinAgreesWithMeasuringTheChangedClip) {
  const Skeleton s = testing::small_skeleton();
  const Clip original = swinging_clip(s, 40, 20.0);
  const ErrorMeter meter(s, original);
  std::mt19937 rng(2);
  ErrorProbe probe(s, meter, original);
  Clip current = original;
  // Each joint in turn (root included), at several sizes of change: within() must say what the
  // meter says of the whole clip, and set() must leave the probe where the meter is.
  for (int round = 0; round < 3; ++round) {
    for (int joint = 0; joint < s.joint_count(); ++joint) {
      const std::vector<Eigen::Quaterniond> changed =
          jittered(current, joint, 0.002 * (round + 1), rng);
      const Clip candidate = with_rotations(current, joint, changed);
      const double truth = meter.measure(candidate).max_err;
      EXPECT_TRUE(probe.within(joint, changed, truth)) << joint;
      EXPECT_FALSE(probe.within(joint, changed, truth * (1 - 1e-9))) << joint;
      probe.set(joint, changed);
      current = candidate;
      EXPECT_EQ(probe.max_err(), truth) << joint;
    }
  }
}

TEST(ErrorProbe, AChangeBelowAJointLeavesTheOtherPointsAlone) {
  const Skeleton s = testing::small_skeleton();
  const Clip original = swinging_clip(s, 10, 10.0);
  const ErrorMeter meter(s, original);
  const ErrorProbe probe(s, meter, original);
  std::mt19937 rng(3);
  // The arm (joint 3) moves only itself and the hand: a change there is measured, and the
  // probe's copy of the decoded clip is not changed by asking.
  const std::vector<Eigen::Quaterniond> changed = jittered(original, 3, 0.05, rng);
  const double truth = meter.measure(with_rotations(original, 3, changed)).max_err;
  EXPECT_GT(truth, 0.0);
  EXPECT_FALSE(probe.within(3, changed, truth / 2));
  EXPECT_EQ(probe.max_err(), 0.0);
  EXPECT_EQ(probe.decoded().frame_rotations(0)[3].coeffs(),
            original.frame_rotations(0)[3].coeffs());
}

TEST(ErrorProbe, TooFewRotationsOrABadJointAreNotWithin) {
  const Skeleton s = testing::small_skeleton();
  const Clip original = swinging_clip(s, 10, 10.0);
  const ErrorMeter meter(s, original);
  const ErrorProbe probe(s, meter, original);
  const std::vector<Eigen::Quaterniond> short_list(5, Eigen::Quaterniond::Identity());
  EXPECT_FALSE(probe.within(1, short_list, 1e9));
  const std::vector<Eigen::Quaterniond> full(10, Eigen::Quaterniond::Identity());
  EXPECT_FALSE(probe.within(-1, full, 1e9));
  EXPECT_FALSE(probe.within(s.joint_count(), full, 1e9));
}

}  // namespace
}  // namespace mocarc::motion
