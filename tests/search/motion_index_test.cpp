#include "search/motion_index.h"

#include <gtest/gtest.h>

#include <limits>

#include "support/synthetic_motion.h"

namespace mocarc::search {
namespace {

FeatureSequence features_of(const motion::Skeleton& s, const motion::Clip& c) {
  auto roles = find_roles(s);
  EXPECT_TRUE(roles);
  auto f = compute_features(s, c, *roles);
  EXPECT_TRUE(f) << f.error().message;
  return f ? *f : FeatureSequence{};
}

// A walk and a wave, each with a moved copy (turned and shifted), a mirrored copy and a faster
// performance; clip ids are 1 to 8 in that order.
class SyntheticIndex : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto s = test::synthetic_humanoid();
    const motion::Clip walk = test::synthetic_walk(s, 6);
    const motion::Clip wave = test::synthetic_wave(s, 6);
    const std::vector<std::pair<std::string, motion::Clip>> clips = {
        {"walk", walk},
        {"walk moved", test::moved(walk, 75, {300, 0, -150})},
        {"walk mirrored", test::mirrored(s, walk)},
        {"walk faster", test::synthetic_walk(s, 4.5, 1.33)},
        {"wave", wave},
        {"wave moved", test::moved(wave, -120, {-80, 0, 500})},
        {"wave mirrored", test::mirrored(s, wave)},
        {"wave faster", test::synthetic_wave(s, 4.5, 1.33)},
    };
    for (const auto& [name, clip] : clips) {
      features.push_back(features_of(s, clip));
      IndexedClip c;
      c.clip_id = static_cast<std::int64_t>(features.size());
      c.skeleton_id = 1;
      c.name = name;
      c.frame_time_s = clip.frame_time_s;
      c.frames = static_cast<std::int64_t>(clip.frame_count);
      index.add(c, features.back());
    }
  }
  std::vector<std::string> ranking(const std::vector<Match>& matches) const {
    std::vector<std::string> names;
    for (const Match& m : matches) names.push_back(index.clips()[m.clip].name);
    return names;
  }
  std::size_t rank_of(const std::vector<std::string>& names, const std::string& name) const {
    return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
  }
  MotionIndex index;
  std::vector<FeatureSequence> features;
};

TEST_F(SyntheticIndex, AWholeClipFindsItsMovedCopyFirstAndItsMirrorNotBefore) {
  for (const std::string motion : {"walk", "wave"}) {
    SCOPED_TRACE(motion);
    const std::size_t self = motion == "walk" ? 0 : 4;
    MatchFilter filter;
    filter.exclude_clip = static_cast<std::int64_t>(self) + 1;
    const auto& f = features[self];
    const auto names = ranking(index.match_clips(make_query(f, 0, f.samples), 7, filter));
    ASSERT_EQ(names.size(), 7u);
    EXPECT_EQ(names[0], motion + " moved");
    EXPECT_GT(rank_of(names, motion + " mirrored"), 0u);
    // The same motion, faster, is nearer than the other motion in every copy.
    const std::string other = motion == "walk" ? "wave" : "walk";
    EXPECT_LT(rank_of(names, motion + " faster"), rank_of(names, other));
    EXPECT_LT(rank_of(names, motion + " faster"), rank_of(names, other + " moved"));
  }
}

TEST_F(SyntheticIndex, TheWaveIsNotItsMirror) {
  MatchFilter filter;
  filter.exclude_clip = 5;
  const auto& f = features[4];
  const auto matches = index.match_clips(make_query(f, 0, f.samples), 7, filter);
  const auto names = ranking(matches);
  // The left-hand wave's mirror waves the right hand: farther than the left-hand wave performed
  // faster.
  EXPECT_LT(rank_of(names, "wave faster"), rank_of(names, "wave mirrored"));
}

TEST_F(SyntheticIndex, ARangeIsFoundWhereItIsInAnotherClip) {
  // Samples 10 to 15 (2 to 3 s) of the wave: the moved copy holds the same samples.
  MatchFilter filter;
  filter.exclude_clip = 5;
  const auto matches = index.match_ranges(make_query(features[4], 10, 5), 5, filter);
  ASSERT_FALSE(matches.empty());
  const Match& best = matches[0];
  EXPECT_EQ(index.clips()[best.clip].name, "wave moved");
  // The wave repeats every 3.33 samples: the best range starts on the same phase.
  EXPECT_NEAR(best.distance, 0.0, 0.05);
  EXPECT_EQ(best.end_sample - best.first_sample, 5);
  // Ranges of one clip do not overlap.
  for (std::size_t i = 0; i < matches.size(); ++i)
    for (std::size_t j = i + 1; j < matches.size(); ++j)
      if (matches[i].clip == matches[j].clip) {
        EXPECT_TRUE(matches[i].end_sample <= matches[j].first_sample ||
                    matches[j].end_sample <= matches[i].first_sample);
      }
}

TEST_F(SyntheticIndex, ARangeOfTheWalkPrefersWalksToWaves) {
  MatchFilter filter;
  filter.exclude_clip = 1;
  const auto names = ranking(index.match_ranges(make_query(features[0], 5, 5), 3, filter));
  ASSERT_EQ(names.size(), 3u);
  for (const std::string& n : names) EXPECT_EQ(n.rfind("walk", 0), 0u) << n;
}

TEST_F(SyntheticIndex, FiltersLeaveClipsOut) {
  MatchFilter filter;
  filter.exclude_clip = 5;
  filter.only_skeleton = 2;  // no clip has it
  const auto& f = features[4];
  EXPECT_TRUE(index.match_clips(make_query(f, 0, f.samples), 3, filter).empty());
  EXPECT_TRUE(index.match_ranges(make_query(f, 0, 5), 3, filter).empty());
}

// Early abandoning gives up only on what is above its bound, and changes no distance it keeps.
TEST(Dtw, AbandonsOnlyAboveItsBound) {
  std::vector<float> ramp(10 * kDescriptorDims, 0.0f), flat(10 * kDescriptorDims, 0.5f);
  for (int i = 0; i < 10; ++i) ramp[i * kDescriptorDims] = static_cast<float>(i) / 10;
  const double exact = dtw_distance(ramp.data(), 10, flat.data(), 10);
  ASSERT_GT(exact, 0.0);
  EXPECT_EQ(dtw_distance(ramp.data(), 10, flat.data(), 10, exact * 1.01), exact);
  EXPECT_EQ(dtw_distance(ramp.data(), 10, flat.data(), 10, exact), exact);  // a tie is kept
  EXPECT_EQ(dtw_distance(ramp.data(), 10, flat.data(), 10, exact * 0.5),
            std::numeric_limits<double>::infinity());
}

TEST(Dtw, AStretchedSequenceIsCloserThanAnotherOne) {
  // One value varying: a ramp, the ramp at half speed, and a constant.
  std::vector<float> ramp(10 * kDescriptorDims, 0.0f), slow(20 * kDescriptorDims, 0.0f),
      flat(10 * kDescriptorDims, 0.5f);
  for (int i = 0; i < 10; ++i) ramp[i * kDescriptorDims] = static_cast<float>(i) / 10;
  for (int i = 0; i < 20; ++i) slow[i * kDescriptorDims] = static_cast<float>(i) / 20;
  EXPECT_LT(dtw_distance(ramp.data(), 10, slow.data(), 20), 0.03);  // half a step, on average
  EXPECT_GT(dtw_distance(ramp.data(), 10, flat.data(), 10), 0.1);
  EXPECT_EQ(dtw_distance(ramp.data(), 10, ramp.data(), 10), 0.0);
  // The ramp's middle is found inside it.
  const auto m = subsequence_dtw(ramp.data() + 3 * kDescriptorDims, 4, ramp.data(), 10);
  EXPECT_EQ(m.first, 3);
  EXPECT_EQ(m.end, 7);
  EXPECT_EQ(m.distance, 0.0);
}

}  // namespace
}  // namespace mocarc::search
