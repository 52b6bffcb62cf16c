#include "search/pose_features.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <random>

#include "support/synthetic_motion.h"
#include "support/test_support.h"

namespace mocarc::search {
namespace {

FeatureSequence features_of(const motion::Skeleton& s, const motion::Clip& c) {
  auto roles = find_roles(s);
  EXPECT_TRUE(roles) << roles.error().message;
  auto f = compute_features(s, c, *roles);
  EXPECT_TRUE(f) << f.error().message;
  return f ? *f : FeatureSequence{};
}

int largest_difference(const FeatureSequence& a, const FeatureSequence& b) {
  int most = 0;
  for (std::size_t i = 0; i < a.values.size(); ++i)
    most = std::max(most, std::abs(a.values[i] - b.values[i]));
  return most;
}

TEST(PoseFeatures, SamplesFiveTimesASecondWhateverTheFrameRate) {
  EXPECT_EQ(sample_count(300, 1.0 / 30), 50);  // 10 s at 30 fps: samples at 0, 0.2 ... 9.8 s
  EXPECT_EQ(sample_count(1200, 1.0 / 120), 50);
  EXPECT_EQ(sample_count(1, 1.0 / 30), 1);
  EXPECT_EQ(frame_of_sample(3, 1.0 / 30), 18);
  EXPECT_EQ(sample_at_frame(18, 1.0 / 30), 3);
  EXPECT_EQ(sample_at_frame(19, 1.0 / 30), 4);
}

TEST(PoseFeatures, DoNotDependOnWhereTheActorStandsOrFaces) {
  const auto s = test::synthetic_humanoid();
  const auto walk = test::synthetic_walk(s, 4);
  const auto a = features_of(s, walk);
  const auto b = features_of(s, test::moved(walk, 137, {250, 0, -420}));
  ASSERT_EQ(a.samples, 20);
  ASSERT_EQ(a.samples, b.samples);
  EXPECT_LE(largest_difference(a, b), 1);  // one quantisation step of rounding
}

TEST(PoseFeatures, KeepLeftAndRightApart) {
  const auto s = test::synthetic_humanoid();
  const auto wave = test::synthetic_wave(s, 3);
  const auto a = features_of(s, wave);
  const auto m = features_of(s, test::mirrored(s, wave));
  // The left hand is up in the wave and down in its mirror: far more than rounding.
  EXPECT_GT(largest_difference(a, m), 30);
  // The left hand's height (effector 1, y) in the wave is the right hand's in the mirror.
  for (std::int32_t i = 0; i < a.samples; ++i) EXPECT_NEAR(a.sample(i)[4], m.sample(i)[7], 1);
}

TEST(PoseFeatures, DivideLengthsByTheBodysSize) {
  const auto s = test::synthetic_humanoid();
  motion::Skeleton big = s;
  for (auto& j : big.joints) j.offset *= 2.54;
  motion::Clip walk = test::synthetic_walk(s, 2);
  motion::Clip big_walk = walk;
  for (auto& t : big_walk.translations) t *= 2.54;
  EXPECT_LE(largest_difference(features_of(s, walk), features_of(big, big_walk)), 1);
}

TEST(PoseFeatures, RoundTripThroughTheStoredForm) {
  const auto s = test::synthetic_humanoid();
  const auto f = features_of(s, test::synthetic_walk(s, 2));
  const Bytes blob = encode_features(f);
  auto back = decode_features(blob, "walk");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->values, f.values);
  EXPECT_EQ(back->samples, f.samples);
  EXPECT_EQ(back->roles.joint, f.roles.joint);
}

TEST(PoseFeatures, HostileStoredFormsAreRefusedNotRead) {
  const auto s = test::synthetic_humanoid();
  const Bytes blob = encode_features(features_of(s, test::synthetic_walk(s, 2)));
  std::mt19937 rng(15);
  for (int trial = 0; trial < 200; ++trial) {
    Bytes bad = blob;
    test::mutate_bytes(bad, rng);
    auto decoded = decode_features(bad, "mutated");
    if (!decoded) {
      EXPECT_EQ(decoded.error().code, ErrorCode::kCorrupt);
    }
  }
  Bytes cut(blob.begin(), blob.begin() + 10);
  EXPECT_FALSE(decode_features(cut, "cut"));
}

TEST(PoseFeatures, ARestPoseWithoutSidesIsAnError) {
  motion::Skeleton s;
  using C = motion::ChannelType;
  for (const char* name : {"Hips", "Head", "LeftHand", "RightHand", "LeftFoot", "RightFoot"}) {
    s.joints.push_back({name,
                        s.joints.empty() ? -1 : 0,
                        s.joints.empty() ? Eigen::Vector3d(0, 0, 0) : Eigen::Vector3d(0, 1, 0),
                        {C::kXrotation},
                        std::nullopt});
  }
  motion::Clip c;
  c.frame_time_s = 1.0 / 30;
  c.joint_count = s.joint_count();
  c.resize(10);
  auto roles = find_roles(s);
  ASSERT_TRUE(roles);
  auto f = compute_features(s, c, *roles);
  ASSERT_FALSE(f);
  EXPECT_EQ(f.error().code, ErrorCode::kInvalidInput);
}

}  // namespace
}  // namespace mocarc::search
