#include "motion/kinematics.h"

#include <gtest/gtest.h>

#include <numbers>

#include "motion/pose_channels.h"
#include "test_skeletons.h"

namespace mocarc::motion {
namespace {

TEST(ForwardKinematics, RestPoseIsSumOfOffsets) {
  const Skeleton s = testing::small_skeleton();
  std::vector<double> row(s.channel_count(), 0.0);
  // hand has position channels X and Z: set them to its rest offset (Y keeps the offset).
  row[14] = 4.0;
  row[15] = 0.0;
  const Clip clip = clip_from_rows(s, 0.01, row, 1);
  const ForwardKinematics fk(s);
  std::vector<Eigen::Vector3d> p(fk.point_count());
  fk.positions(clip, 0, p.data());
  EXPECT_TRUE(p[1].isApprox(Eigen::Vector3d(0, 10, 0)));
  EXPECT_TRUE(p[2].isApprox(Eigen::Vector3d(0, 15, 0)));
  EXPECT_TRUE(p[4].isApprox(Eigen::Vector3d(7, 8, 0)));
  EXPECT_TRUE(p[5].isApprox(Eigen::Vector3d(0, 17, 0)));  // head End Site
}

TEST(ForwardKinematics, RotationsAndTranslationsCompose) {
  const Skeleton s = testing::small_skeleton();
  std::vector<double> row(s.channel_count(), 0.0);
  row[0] = 1.0;   // root X
  row[3] = 90.0;  // root Zrotation: +Y goes to -X
  row[14] = 4.0;
  const Clip clip = clip_from_rows(s, 0.01, row, 1);
  const ForwardKinematics fk(s);
  std::vector<Eigen::Vector3d> p(fk.point_count());
  fk.positions(clip, 0, p.data());
  EXPECT_NEAR((p[0] - Eigen::Vector3d(1, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((p[1] - Eigen::Vector3d(-9, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((p[5] - Eigen::Vector3d(-16, 0, 0)).norm(), 0.0, 1e-12);
  // arm offset (3, 8, 0) rotated by 90 about Z is (-8, 3, 0), hand adds (4, 0, 0) rotated: (0, 4,
  // 0).
  EXPECT_NEAR((p[4] - Eigen::Vector3d(1 - 8, 3 + 4, 0)).norm(), 0.0, 1e-12);
}

TEST(PoseChannels, RowsRoundTripThroughTheClip) {
  const Skeleton s = testing::small_skeleton();
  const PoseChannels channels(s);
  ASSERT_EQ(channels.channel_count(), s.channel_count());
  std::vector<double> rows;
  for (int f = 0; f < 50; ++f) {
    for (int c = 0; c < s.channel_count(); ++c)
      rows.push_back(std::sin(0.1 * f + c) * 170.0 + 3.0 * f);
  }
  const Clip clip = clip_from_rows(s, 1.0 / 120, rows, 50);
  const std::vector<double> back = channels.all_rows(clip);
  // The rows' Euler anchors keep every angle on the source's branch and turn, so the angles
  // (which grow past 180) come back as written.
  EXPECT_FALSE(clip.euler_anchors.empty());
  for (std::size_t i = 0; i < rows.size(); ++i) EXPECT_NEAR(back[i], rows[i], 1e-9) << i;
  const Clip again = clip_from_rows(s, 1.0 / 120, back, 50);
  const ForwardKinematics fk(s);
  const auto a = fk.all_positions(clip), b = fk.all_positions(again);
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR((a[i] - b[i]).norm(), 0.0, 1e-9);
  for (std::size_t i = s.channel_count(); i < rows.size(); ++i) {
    // Continuity: consecutive frames differ by the source's small steps, not by turns.
    EXPECT_LT(std::abs(back[i] - back[i - s.channel_count()]), 60.0) << i;
  }
}

// Writers take rows frame by frame: worked out one at a time they equal all_rows, anchors
// included; given, they are the rows given.
TEST(ChannelRows, FrameByFrameEqualsAllRowsAndGivenRowsPassThrough) {
  const Skeleton s = testing::small_skeleton();
  const PoseChannels channels(s);
  const auto n = static_cast<std::size_t>(s.channel_count());
  std::vector<double> rows;
  for (int f = 0; f < 40; ++f) {
    for (std::size_t c = 0; c < n; ++c) rows.push_back(std::cos(0.2 * f + c) * 175.0 + 5.0 * f);
  }
  const Clip clip = clip_from_rows(s, 1.0 / 60, rows, 40);
  ASSERT_FALSE(clip.euler_anchors.empty());
  const std::vector<double> all = channels.all_rows(clip);
  ChannelRows worked_out(channels, clip, {});
  for (std::size_t f = 0; f < clip.frame_count; ++f) {
    const double* row = worked_out.row(f);
    for (std::size_t c = 0; c < n; ++c) EXPECT_EQ(row[c], all[f * n + c]) << f << " " << c;
  }
  std::vector<double> given(all.size());
  for (std::size_t i = 0; i < given.size(); ++i) given[i] = static_cast<double>(i);
  ChannelRows passed(channels, clip, given);
  EXPECT_EQ(passed.row(7), given.data() + 7 * n);
}

}  // namespace
}  // namespace mocarc::motion
