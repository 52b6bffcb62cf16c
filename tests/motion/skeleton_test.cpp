#include "motion/skeleton.h"

#include <gtest/gtest.h>

#include "test_skeletons.h"

namespace mocarc::motion {
namespace {

TEST(Skeleton, DerivedCounts) {
  const Skeleton s = testing::small_skeleton();
  EXPECT_EQ(s.joint_count(), 5);
  EXPECT_EQ(s.channel_count(), 6 + 3 + 3 + 2 + 2);
  EXPECT_EQ(s.point_count(), 6);
  EXPECT_EQ(s.translated_joints(), (std::vector<int>{0, 4}));
  EXPECT_EQ(s.find("arm"), 3);
  EXPECT_EQ(s.find("nope"), -1);
  const RotationOrder o = s.rotation_order(0);
  EXPECT_EQ(o.count, 3);
  EXPECT_EQ(o.axes[0], 2);
  EXPECT_EQ(o.axes[1], 0);
  EXPECT_EQ(o.axes[2], 1);
}

TEST(Skeleton, SerializeRoundTrip) {
  const Skeleton s = testing::small_skeleton();
  auto back = Skeleton::deserialize(s.serialize());
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_TRUE(*back == s);
}

TEST(Skeleton, DeserializeRejectsEveryCorruption) {
  const Bytes bytes = testing::small_skeleton().serialize();
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    Bytes bad = bytes;
    bad[i] ^= 0x5a;
    auto r = Skeleton::deserialize(bad);
    EXPECT_FALSE(r.ok()) << "byte " << i;
    if (!r.ok()) {
      EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
    }
  }
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    EXPECT_FALSE(Skeleton::deserialize(ByteView(bytes.data(), n)).ok()) << "length " << n;
  }
}

TEST(Skeleton, ValidateRejects) {
  Skeleton dup = testing::small_skeleton();
  dup.joints[3].name = "spine";
  EXPECT_NE(dup.validate().error().message.find("duplicate joint name 'spine'"), std::string::npos);

  Skeleton control = testing::small_skeleton();
  control.joints[2].name = std::string(
      "he\x01"
      "ad");
  EXPECT_NE(control.validate().error().message.find("control character"), std::string::npos);

  Skeleton brace = testing::small_skeleton();
  brace.joints[2].name = "head {";
  EXPECT_NE(brace.validate().error().message.find("joint 2 name holds a brace"), std::string::npos);

  Skeleton order = testing::small_skeleton();
  order.joints[1].parent = 3;
  EXPECT_NE(order.validate().error().message.find("parents must precede"), std::string::npos);

  Skeleton twice = testing::small_skeleton();
  twice.joints[1].channels.push_back(ChannelType::kZrotation);
  EXPECT_NE(twice.validate().error().message.find("twice"), std::string::npos);

  EXPECT_FALSE(Skeleton{}.validate().ok());
  EXPECT_TRUE(testing::small_skeleton().validate().ok());
}

}  // namespace
}  // namespace mocarc::motion
