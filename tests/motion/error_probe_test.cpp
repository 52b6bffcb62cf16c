#include "motion/error_probe.h"

#include <gtest/gtest.h>

#include <cmath>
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

// Every test runs on joint positions (shell distance 0) and on ACL's shell metric (3 units), where
// the probe must agree with the meter's metric_max_err as it does with max_err.
class ErrorProbeOnMetric : public ::testing::TestWithParam<double> {};
INSTANTIATE_TEST_SUITE_P(JointsAndShell, ErrorProbeOnMetric, ::testing::Values(0.0, 3.0));

TEST_P(ErrorProbeOnMetric, StartsAtTheMetersMaxError) {
  const Skeleton s = testing::small_skeleton();
  const Clip original = swinging_clip(s, 40, 20.0);
  std::mt19937 rng(1);
  const Clip decoded = with_rotations(original, 1, jittered(original, 1, 0.01, rng));
  const ErrorMeter meter(s, original, GetParam());
  const ErrorProbe probe(s, meter, decoded);
  EXPECT_GT(probe.max_err(), 0.0);
  EXPECT_EQ(probe.max_err(), meter.measure(decoded).metric_max_err);
}

TEST_P(ErrorProbeOnMetric, WithinAgreesWithMeasuringTheChangedClip) {
  const Skeleton s = testing::small_skeleton();
  const Clip original = swinging_clip(s, 40, 20.0);
  const ErrorMeter meter(s, original, GetParam());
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
      const double truth = meter.measure(candidate).metric_max_err;
      EXPECT_TRUE(probe.within(joint, changed, truth)) << joint;
      EXPECT_FALSE(probe.within(joint, changed, truth * (1 - 1e-9))) << joint;
      probe.set(joint, changed);
      current = candidate;
      EXPECT_EQ(probe.max_err(), truth) << joint;
    }
  }
}

TEST_P(ErrorProbeOnMetric, AChangeBelowAJointLeavesTheOtherPointsAlone) {
  const Skeleton s = testing::small_skeleton();
  const Clip original = swinging_clip(s, 10, 10.0);
  const ErrorMeter meter(s, original, GetParam());
  const ErrorProbe probe(s, meter, original);
  std::mt19937 rng(3);
  // The arm (joint 3) moves only itself and the hand: a change there is measured, and the
  // probe's copy of the decoded clip is not changed by asking.
  const std::vector<Eigen::Quaterniond> changed = jittered(original, 3, 0.05, rng);
  const double truth = meter.measure(with_rotations(original, 3, changed)).metric_max_err;
  EXPECT_GT(truth, 0.0);
  EXPECT_FALSE(probe.within(3, changed, truth / 2));
  EXPECT_EQ(probe.max_err(), 0.0);
  EXPECT_EQ(probe.decoded().frame_rotations(0)[3].coeffs(),
            original.frame_rotations(0)[3].coeffs());
}

// The largest error of frame f of `decoded`, as the meter measures that frame alone.
double frame_truth(const Skeleton& s, const Clip& original, const Clip& decoded, std::size_t f,
                   double shell) {
  return ErrorMeter(s, original.slice(f, 1), shell).measure(decoded.slice(f, 1)).metric_max_err;
}

TEST_P(ErrorProbeOnMetric, FrameSettersAgreeWithMeasuringTheChangedFrame) {
  const Skeleton s = testing::small_skeleton();
  const Clip original = swinging_clip(s, 12, 20.0);
  const ErrorMeter meter(s, original, GetParam());
  std::mt19937 rng(4);
  Clip current = with_rotations(original, 1, jittered(original, 1, 0.003, rng));
  ErrorProbe probe(s, meter, current);
  for (std::size_t f : {0u, 5u, 11u}) {
    for (int joint = 0; joint < s.joint_count(); ++joint) {
      const Eigen::Quaterniond changed = jittered(current, joint, 0.004, rng)[f];
      Clip candidate = current;
      candidate.frame_rotations(f)[joint] = changed;
      const double truth = frame_truth(s, original, candidate, f, GetParam());
      EXPECT_EQ(probe.frame_error(joint, f, changed), truth) << f << " " << joint;
      EXPECT_TRUE(probe.frame_within(joint, f, changed, truth)) << f << " " << joint;
      EXPECT_FALSE(probe.frame_within(joint, f, changed, truth * (1 - 1e-9))) << f << " " << joint;
      probe.set_frame(joint, f, changed);
      current = candidate;
      // The frame now holds the change. The whole clip's figure stays an upper bound (a point's
      // maximum over frames is not lowered by one frame's change).
      EXPECT_EQ(probe.frame_error(joint, f, changed), truth) << f << " " << joint;
      EXPECT_EQ(probe.decoded().frame_rotations(f)[joint].coeffs(), changed.coeffs());
      EXPECT_GE(probe.max_err(), meter.measure(current).metric_max_err) << f << " " << joint;
    }
  }
  // Setting several joints of one frame at once.
  const std::vector<int> joints = {1, 2, 3};
  std::vector<Eigen::Quaterniond> rotations;
  for (int j : joints) rotations.push_back(jittered(current, j, 0.01, rng)[7]);
  for (std::size_t i = 0; i < joints.size(); ++i)
    current.frame_rotations(7)[joints[i]] = rotations[i];
  const double truth7 = frame_truth(s, original, current, 7, GetParam());
  EXPECT_EQ(probe.set_frame_rotations(7, joints, rotations), truth7);
  EXPECT_EQ(probe.frame_error(0, 7, current.frame_rotations(7)[0]), truth7);
  // A frame whose points outside the changed joint's subtree miss the limit is not within.
  EXPECT_FALSE(probe.frame_within(3, 7, current.frame_rotations(7)[3], truth7 / 2));
  // Out of range: never within, and nothing is set.
  EXPECT_FALSE(probe.frame_within(1, 12, Eigen::Quaterniond::Identity(), 1e9));
  EXPECT_FALSE(probe.frame_within(-1, 0, Eigen::Quaterniond::Identity(), 1e9));
  EXPECT_TRUE(std::isinf(probe.frame_error(s.joint_count(), 0, Eigen::Quaterniond::Identity())));
  EXPECT_TRUE(std::isinf(probe.set_frame_rotations(12, joints, rotations)));
}

// A joint and every joint below it changed at once (as under compensation, codec/pga): the
// subtree functions agree with the meter, for whole trajectories and for one frame.
TEST_P(ErrorProbeOnMetric, SubtreeSettersAgreeWithMeasuringTheChangedClip) {
  const Skeleton s = testing::small_skeleton();
  const Clip original = swinging_clip(s, 12, 20.0);
  const ErrorMeter meter(s, original, GetParam());
  std::mt19937 rng(6);
  Clip current = original;
  ErrorProbe probe(s, meter, current);
  for (int joint = 0; joint < s.joint_count(); ++joint) {
    Clip candidate = current;
    for (int d = joint; d < s.joint_count(); ++d) {
      bool below = false;
      for (int a = d; a >= 0 && !below; a = s.joints[a].parent) below = a == joint;
      if (below) candidate = with_rotations(candidate, d, jittered(candidate, d, 0.003, rng));
    }
    const double truth = meter.measure(candidate).metric_max_err;
    EXPECT_TRUE(probe.within_subtree(joint, candidate.rotations, truth)) << joint;
    EXPECT_FALSE(probe.within_subtree(joint, candidate.rotations, truth * (1 - 1e-9))) << joint;
    probe.set_subtree(joint, candidate.rotations);
    current = candidate;
    EXPECT_EQ(probe.max_err(), truth) << joint;
    EXPECT_EQ(probe.decoded().rotations.back().coeffs(), current.rotations.back().coeffs());
  }
  // One frame: the error with the spine's subtree (spine and head) changed, then the same once
  // set.
  Clip frame_changed = current;
  for (int d : {1, 2}) frame_changed.frame_rotations(4)[d] = jittered(current, d, 0.01, rng)[4];
  const double truth4 = frame_truth(s, original, frame_changed, 4, GetParam());
  EXPECT_EQ(probe.frame_error_with(1, 4, frame_changed.frame_rotations(4)), truth4);
  EXPECT_EQ(probe.set_frame_subtree(1, 4, frame_changed.frame_rotations(4)), truth4);
  EXPECT_EQ(probe.frame_error(0, 4, frame_changed.frame_rotations(4)[0]), truth4);
  // Too few rotations or a bad joint: never within, and nothing is set.
  EXPECT_FALSE(probe.within_subtree(1, std::span(current.rotations).first(3), 1e9));
  EXPECT_FALSE(probe.within_subtree(-1, current.rotations, 1e9));
  EXPECT_TRUE(std::isinf(probe.frame_error_with(1, 12, frame_changed.frame_rotations(4))));
  EXPECT_TRUE(std::isinf(probe.set_frame_subtree(-1, 0, frame_changed.frame_rotations(4))));
}

// The root's translation moves every point of its frame: the translation setters agree with the
// meter too, and refuse a joint that is not a translated root.
TEST_P(ErrorProbeOnMetric, RootTranslationSettersAgreeWithMeasuringTheChangedFrame) {
  const Skeleton s = testing::small_skeleton();
  const Clip original = swinging_clip(s, 12, 20.0);
  const ErrorMeter meter(s, original, GetParam());
  std::mt19937 rng(6);
  std::normal_distribution<double> noise(0.0, 0.05);
  Clip current = with_rotations(original, 2, jittered(original, 2, 0.003, rng));
  ErrorProbe probe(s, meter, current);
  ASSERT_EQ(s.translated_joints().front(), 0);
  for (std::size_t f : {0u, 4u, 11u}) {
    for (int round = 0; round < 3; ++round) {
      const Eigen::Vector3d moved =
          current.frame_translations(f)[0] + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      Clip candidate = current;
      candidate.frame_translations(f)[0] = moved;
      const double truth = frame_truth(s, original, candidate, f, GetParam());
      EXPECT_EQ(probe.frame_error_with_translation(0, f, moved), truth) << f;
      EXPECT_EQ(probe.set_frame_translation(0, f, moved), truth) << f;
      current = candidate;
      EXPECT_EQ(probe.decoded().frame_translations(f)[0], moved);
      // The rotation setters see the new translation.
      EXPECT_EQ(probe.frame_error(1, f, current.frame_rotations(f)[1]), truth) << f;
      EXPECT_GE(probe.max_err(), meter.measure(current).metric_max_err) << f;
    }
  }
  // The hand has a translation but a parent; joint 1 has none; frame 12 does not exist.
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  EXPECT_TRUE(std::isinf(probe.frame_error_with_translation(4, 0, zero)));
  EXPECT_TRUE(std::isinf(probe.set_frame_translation(1, 0, zero)));
  EXPECT_TRUE(std::isinf(probe.set_frame_translation(0, 12, zero)));
  EXPECT_EQ(probe.decoded().frame_translations(0)[0], current.frame_translations(0)[0]);
}

TEST_P(ErrorProbeOnMetric, TooFewRotationsOrABadJointAreNotWithin) {
  const Skeleton s = testing::small_skeleton();
  const Clip original = swinging_clip(s, 10, 10.0);
  const ErrorMeter meter(s, original, GetParam());
  const ErrorProbe probe(s, meter, original);
  const std::vector<Eigen::Quaterniond> short_list(5, Eigen::Quaterniond::Identity());
  EXPECT_FALSE(probe.within(1, short_list, 1e9));
  const std::vector<Eigen::Quaterniond> full(10, Eigen::Quaterniond::Identity());
  EXPECT_FALSE(probe.within(-1, full, 1e9));
  EXPECT_FALSE(probe.within(s.joint_count(), full, 1e9));
}

}  // namespace
}  // namespace mocarc::motion
