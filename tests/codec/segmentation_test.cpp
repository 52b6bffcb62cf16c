#include "codec/segmentation.h"

#include <gtest/gtest.h>

#include <cmath>

#include "support/test_support.h"

namespace mocarc::codec {
namespace {

// Frames [0, n) swing one set of joints, frames [n, 2n) another, about the first frame's pose.
motion::Clip two_behaviours(const io::MotionFile& m, std::size_t n, std::vector<int> first_joints,
                            std::vector<int> second_joints) {
  motion::Clip clip = m.clip.slice(0, 1);
  const motion::Clip rest = clip;
  clip.resize(2 * n);
  for (std::size_t f = 0; f < 2 * n; ++f) {
    std::copy_n(rest.rotations.begin(), rest.joint_count,
                clip.rotations.begin() + f * rest.joint_count);
    std::copy_n(rest.translations.begin(), rest.translated_joints.size(),
                clip.translations.begin() + f * rest.translated_joints.size());
    const double phase = 2.0 * std::numbers::pi * static_cast<double>(f) * clip.frame_time_s;
    const std::vector<int>& joints = f < n ? first_joints : second_joints;
    for (std::size_t i = 0; i < joints.size(); ++i) {
      const Eigen::Vector3d axis = i % 2 == 0 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitZ();
      clip.frame_rotations(f)[joints[i]] =
          rest.rotations[joints[i]] *
          Eigen::Quaterniond(Eigen::AngleAxisd(0.8 * std::sin(phase + i), axis));
    }
  }
  return clip;
}

void expect_partition(const std::vector<FrameSpan>& spans, std::size_t frames) {
  ASSERT_FALSE(spans.empty());
  std::size_t next = 0;
  for (const FrameSpan& s : spans) {
    EXPECT_EQ(s.first, next);
    EXPECT_GT(s.count, 0u);
    next = s.first + s.count;
  }
  EXPECT_EQ(next, frames);
}

TEST(Segmentation, FindsTheBoundaryBetweenTwoMotions) {
  const io::MotionFile m = test::load_data_bvh("02_01.bvh");  // 120 fps
  const std::size_t n = 20 * 120;                             // 20 s of each
  const motion::Clip clip = two_behaviours(m, n, {2, 3, 4}, {12, 13, 14, 18, 19});
  SegmentationOptions options;
  const std::vector<FrameSpan> spans = segment_motion(m.skeleton, clip, options);
  expect_partition(spans, clip.frame_count);
  ASSERT_EQ(spans.size(), 2u);
  // Within the snap distance (plus the analysis rate's step) of the true boundary.
  EXPECT_NEAR(static_cast<double>(spans[1].first), static_cast<double>(n), 0.6 * 120);
}

TEST(Segmentation, OneBehaviourStaysOneSegment) {
  const io::MotionFile m = test::load_data_bvh("02_01.bvh");
  const std::size_t n = 20 * 120;
  const motion::Clip clip = two_behaviours(m, n, {2, 3, 4}, {2, 3, 4});
  const std::vector<FrameSpan> spans = segment_motion(m.skeleton, clip, SegmentationOptions{});
  expect_partition(spans, clip.frame_count);
  EXPECT_EQ(spans.size(), 1u);
}

TEST(Segmentation, RespectsMinimumAndMaximumLengths) {
  const io::MotionFile m = test::load_data_bvh("02_01.bvh");
  const std::size_t n = 20 * 120;
  const motion::Clip clip = two_behaviours(m, n, {2, 3, 4}, {2, 3, 4});
  SegmentationOptions options;
  options.min_seconds = 5.0;
  options.max_seconds = 12.0;
  const std::vector<FrameSpan> spans = segment_motion(m.skeleton, clip, options);
  expect_partition(spans, clip.frame_count);
  EXPECT_GE(spans.size(), 3u);
  for (const FrameSpan& s : spans) EXPECT_GE(s.count, 5u * 120) << s.first;
  // A clip shorter than two minimum segments is never cut.
  options.min_seconds = 30.0;
  EXPECT_EQ(segment_motion(m.skeleton, clip, options).size(), 1u);
  EXPECT_TRUE(segment_motion(m.skeleton, clip.slice(0, 0), options).empty());
}

}  // namespace
}  // namespace mocarc::codec
