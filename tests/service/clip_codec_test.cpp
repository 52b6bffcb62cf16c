#include "service/clip_codec.h"

#include <gtest/gtest.h>

#include "io/bvh_reader.h"
#include "support/test_support.h"

namespace mocarc::service {
namespace {

TEST(FrameRange, ParsesEveryForm) {
  auto all = parse_frame_range(":", 100);
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->first, 0);
  EXPECT_EQ(all->count, 100);
  auto head = parse_frame_range(":10", 100);
  ASSERT_TRUE(head.ok());
  EXPECT_EQ(head->count, 10);
  auto tail = parse_frame_range("95:", 100);
  ASSERT_TRUE(tail.ok());
  EXPECT_EQ(tail->first, 95);
  EXPECT_EQ(tail->count, 5);
  auto empty = parse_frame_range("7:7", 100);
  ASSERT_TRUE(empty.ok());
  EXPECT_EQ(empty->count, 0);
}

TEST(FrameRange, RejectsWithMessages) {
  EXPECT_NE(parse_frame_range("9:3", 100).error().message.find("reversed"), std::string::npos);
  EXPECT_NE(parse_frame_range("0:101", 100).error().message.find("has 100 frames"),
            std::string::npos);
  for (const char* bad : {"", "5", "a:b", "-1:3", "1:2:3", " 1:2", "1.5:3"}) {
    auto r = parse_frame_range(bad, 100);
    EXPECT_FALSE(r.ok()) << bad;
    if (!r.ok()) {
      EXPECT_EQ(r.error().code, ErrorCode::kUsage);
    }
  }
}

TEST(EncodeChecked, MeetsTheToleranceAndReportsIt) {
  auto m = io::read_bvh_file(test::data_file("02_01.bvh").string());
  ASSERT_TRUE(m.ok()) << m.error().message;
  const auto codec = codec::make_codec("reference");
  const codec::ErrorTarget target{codec::ErrorTargetKind::kTolerance, 0.05};
  auto e = encode_checked(*codec, m->skeleton, m->clip, target);
  ASSERT_TRUE(e.ok()) << e.error().message;
  EXPECT_LE(e->achieved.max_err, 0.05);
  EXPECT_GT(e->achieved.max_err, 0.0);
  EXPECT_GT(e->achieved.d, 0.0);
}

// A codec that drops every rotation: its output must be refused, not stored.
class LossyCodec final : public codec::Codec {
 public:
  std::string_view name() const override { return "lossy"; }
  Result<codec::EncodedClip> encode(const motion::Skeleton& s, const motion::Clip& c,
                                    const codec::ErrorTarget& t,
                                    const codec::EncodeContext& context) const override {
    return inner_->encode(s, c, t, context);
  }
  Result<motion::Clip> decode(const motion::Skeleton& s, ByteView h,
                              std::span<const codec::ModelRef> models,
                              std::span<const codec::BlockRef> b, std::size_t total,
                              std::size_t first, std::size_t count) const override {
    auto clip = inner_->decode(s, h, models, b, total, first, count);
    if (clip) {
      for (auto& q : clip->rotations) q = Eigen::Quaterniond::Identity();
    }
    return clip;
  }

 private:
  std::unique_ptr<codec::Codec> inner_ = codec::make_codec("reference");
};

TEST(EncodeChecked, RefusesAnEncoderThatMissesTheTarget) {
  auto m = io::read_bvh_file(test::data_file("02_01.bvh").string());
  ASSERT_TRUE(m.ok());
  const codec::ErrorTarget target{codec::ErrorTargetKind::kTolerance, 0.05};
  auto e = encode_checked(LossyCodec(), m->skeleton, m->clip, target);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().code, ErrorCode::kToleranceMissed);
  EXPECT_NE(e.error().message.find("missed the tolerance"), std::string::npos) << e.error().message;
}

}  // namespace
}  // namespace mocarc::service
