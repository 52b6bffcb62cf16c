#include "service/decoded_frames.h"

#include <gtest/gtest.h>

#include <vector>

#include "io/bvh_reader.h"
#include "motion/pose_channels.h"
#include "support/test_support.h"

namespace mocarc::service {
namespace {

DecodedFrames frames_of(const motion::Skeleton& skeleton, const motion::Clip& clip) {
  return DecodedFrames{clip, motion::PoseChannels(skeleton).all_rows(clip)};
}

// A range cut from pieces equals that range of the whole: its rotations, translations, Euler
// anchors (folded to its first frame) and channel rows, wherever it starts and ends.
TEST(CutRange, EqualsTheRangeOfTheWhole) {
  auto m = io::read_bvh_file(test::data_file("02_01.bvh").string());
  ASSERT_TRUE(m.ok()) << m.error().message;
  const motion::Clip& whole = m->clip;
  const std::vector<std::size_t> starts = {0, 64, 128, 192, 256, 320};
  std::vector<DecodedFrames> tiles;
  for (std::size_t i = 0; i < starts.size(); ++i) {
    const std::size_t end = i + 1 < starts.size() ? starts[i + 1] : whole.frame_count;
    tiles.push_back(frames_of(m->skeleton, whole.slice(starts[i], end - starts[i])));
  }
  const DecodedFrames all = frames_of(m->skeleton, whole);
  const std::size_t n = all.rows.size() / whole.frame_count;
  for (const auto& [first, count] : std::vector<std::pair<std::int64_t, std::int64_t>>{
           {0, 344}, {0, 1}, {63, 2}, {64, 64}, {100, 200}, {343, 1}, {127, 130}}) {
    std::vector<FramePiece> pieces;
    for (std::size_t i = 0; i < starts.size(); ++i) {
      const auto begin = static_cast<std::int64_t>(starts[i]);
      const auto end = begin + static_cast<std::int64_t>(tiles[i].clip.frame_count);
      if (end > first && begin < first + count) pieces.push_back({begin, &tiles[i]});
    }
    const DecodedFrames cut = cut_range(pieces, first, count);
    const motion::Clip expected =
        whole.slice(static_cast<std::size_t>(first), static_cast<std::size_t>(count));
    const std::string label = std::to_string(first) + "+" + std::to_string(count);
    ASSERT_EQ(cut.clip.frame_count, expected.frame_count) << label;
    EXPECT_EQ(cut.clip.frame_time_s, whole.frame_time_s) << label;
    ASSERT_EQ(cut.clip.rotations.size(), expected.rotations.size()) << label;
    for (std::size_t i = 0; i < expected.rotations.size(); ++i) {
      ASSERT_TRUE(cut.clip.rotations[i].coeffs() == expected.rotations[i].coeffs()) << label;
    }
    EXPECT_EQ(cut.clip.translations, expected.translations) << label;
    EXPECT_EQ(cut.clip.euler_anchors, expected.euler_anchors) << label;
    const std::vector<double> rows(
        all.rows.begin() + first * static_cast<std::int64_t>(n),
        all.rows.begin() + (first + count) * static_cast<std::int64_t>(n));
    EXPECT_EQ(cut.rows, rows) << label;
  }
}

}  // namespace
}  // namespace mocarc::service
