#include "codec/pga_codec.h"

#include <gtest/gtest.h>

#include "io/bvh_reader.h"
#include "motion/metrics.h"
#include "support/test_support.h"

namespace mocarc::codec {
namespace {

io::MotionFile load(const std::string& name) {
  auto m = io::read_bvh_file(test::data_file(name).string());
  EXPECT_TRUE(m.ok()) << (m.ok() ? "" : m.error().message);
  return std::move(*m);
}

std::vector<BlockRef> refs_of(const EncodedClip& e) {
  std::vector<BlockRef> refs;
  for (const auto& b : e.blocks)
    refs.push_back({b.stream, b.first_frame, b.frame_count, b.payload});
  return refs;
}

motion::Clip decode_all(const Codec& codec, const io::MotionFile& m, const EncodedClip& e) {
  auto d =
      codec.decode(m.skeleton, e.header, refs_of(e), m.clip.frame_count, 0, m.clip.frame_count);
  EXPECT_TRUE(d.ok()) << (d.ok() ? "" : d.error().message);
  return std::move(*d);
}

TEST(PgaCodec, MeetsToleranceOnEveryFrame) {
  const PgaCodec codec;
  for (const char* file : {"02_01.bvh", "dataset-1_walk_normal_002.bvh"}) {
    const io::MotionFile m = load(file);
    for (double t : {0.05, 0.5}) {
      auto e = codec.encode(m.skeleton, m.clip, {ErrorTargetKind::kTolerance, t});
      ASSERT_TRUE(e.ok()) << e.error().message;
      const auto stats = motion::measure_error(m.skeleton, m.clip, decode_all(codec, m, *e));
      EXPECT_LE(stats.max_err, t) << file;
      EXPECT_NEAR(stats.max_err, e->achieved.max_err, 1e-12);
    }
  }
}

TEST(PgaCodec, MeetsDistortionTargetAndBeatsTheReferenceThere) {
  const PgaCodec pga;
  const auto reference = make_codec("reference");
  const io::MotionFile m = load("05_01.bvh");
  const ErrorTarget target{ErrorTargetKind::kDistortion, 5.0};
  auto e = pga.encode(m.skeleton, m.clip, target);
  ASSERT_TRUE(e.ok()) << e.error().message;
  const auto stats = motion::measure_error(m.skeleton, m.clip, decode_all(pga, m, *e));
  EXPECT_LE(stats.d, 5.0);
  EXPECT_GT(stats.d, 1.0);  // the rate search uses the budget
  auto r = reference->encode(m.skeleton, m.clip, target);
  ASSERT_TRUE(r.ok());
  auto bytes = [](const EncodedClip& c) {
    std::size_t n = c.header.size();
    for (const auto& b : c.blocks) n += b.payload.size();
    return n;
  };
  EXPECT_LT(bytes(*e), bytes(*r));
}

TEST(PgaCodec, IkVariantDecodesByInverseKinematics) {
  PgaOptions options;
  options.forced_variant = PgaVariant::kIk;
  options.candidate_components = {8};
  const PgaCodec codec(options);
  const io::MotionFile m = load("02_01.bvh");
  auto e = codec.encode(m.skeleton, m.clip, {ErrorTargetKind::kDistortion, 5.0});
  ASSERT_TRUE(e.ok()) << e.error().message;
  auto stats = PgaCodec::inspect(e->header);
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(stats->variant, PgaVariant::kIk);
  EXPECT_EQ(stats->components, 8);
  bool has_end_joints = false;
  for (const auto& b : e->blocks) has_end_joints = has_end_joints || b.stream == "end_joints";
  EXPECT_TRUE(has_end_joints);
  const auto measured = motion::measure_error(m.skeleton, m.clip, decode_all(codec, m, *e));
  EXPECT_LE(measured.d, 5.0);
}

TEST(PgaCodec, RangeEqualsSliceOfFullDecode) {
  const PgaCodec codec;
  const io::MotionFile m = load("02_01.bvh");
  auto e = codec.encode(m.skeleton, m.clip, {ErrorTargetKind::kTolerance, 0.1});
  ASSERT_TRUE(e.ok());
  const motion::Clip full = decode_all(codec, m, *e);
  for (auto [first, count] :
       {std::pair<std::size_t, std::size_t>{0, 1}, {100, 200}, {255, 2}, {300, 44}, {343, 1}}) {
    // Only the blocks overlapping the range.
    std::vector<BlockRef> some;
    for (const auto& b : refs_of(*e)) {
      if (b.first_frame < first + count && b.first_frame + b.frame_count > first) some.push_back(b);
    }
    auto part = codec.decode(m.skeleton, e->header, some, m.clip.frame_count, first, count);
    ASSERT_TRUE(part.ok()) << part.error().message;
    ASSERT_EQ(part->frame_count, count);
    const motion::Clip cut = full.slice(first, count);
    for (std::size_t i = 0; i < cut.rotations.size(); ++i)
      EXPECT_EQ(part->rotations[i].coeffs(), cut.rotations[i].coeffs());
    for (std::size_t i = 0; i < cut.translations.size(); ++i)
      EXPECT_EQ(part->translations[i], cut.translations[i]);
  }
  auto outside = codec.decode(m.skeleton, e->header, refs_of(*e), m.clip.frame_count, 340, 10);
  ASSERT_FALSE(outside.ok());
  EXPECT_EQ(outside.error().code, ErrorCode::kUsage);
}

TEST(PgaCodec, DecodingIsDeterministic) {
  const PgaCodec codec;
  const io::MotionFile m = load("dataset-1_dash_normal_001.bvh");
  auto a = codec.encode(m.skeleton, m.clip, {ErrorTargetKind::kDistortion, 3.0});
  auto b = codec.encode(m.skeleton, m.clip, {ErrorTargetKind::kDistortion, 3.0});
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->header, b->header);
  ASSERT_EQ(a->blocks.size(), b->blocks.size());
  for (std::size_t i = 0; i < a->blocks.size(); ++i)
    EXPECT_EQ(a->blocks[i].payload, b->blocks[i].payload);
}

TEST(PgaCodec, CorruptOrTruncatedBytesAreRejected) {
  const PgaCodec codec;
  io::MotionFile m = load("dataset-1_dash_normal_001.bvh");
  auto e = codec.encode(m.skeleton, m.clip, {ErrorTargetKind::kTolerance, 0.5});
  ASSERT_TRUE(e.ok());
  const std::size_t frames = m.clip.frame_count;
  for (std::size_t i = 0; i < e->header.size(); ++i) {
    Bytes bad = e->header;
    bad[i] ^= 0x20;
    auto r = codec.decode(m.skeleton, bad, refs_of(*e), frames, 0, frames);
    ASSERT_FALSE(r.ok()) << "header byte " << i;
    EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
  }
  for (std::size_t bi = 0; bi < e->blocks.size(); ++bi) {
    for (std::size_t n = 0; n < e->blocks[bi].payload.size(); n += 3) {
      EncodedClip cut = *e;
      cut.blocks[bi].payload.resize(n);
      auto r = codec.decode(m.skeleton, cut.header, refs_of(cut), frames, 0, frames);
      ASSERT_FALSE(r.ok()) << "block " << bi << " cut at " << n;
      EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
    }
  }
  EncodedClip missing = *e;
  missing.blocks.pop_back();
  auto r = codec.decode(m.skeleton, missing.header, refs_of(missing), frames, 0, frames);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("blocks"), std::string::npos) << r.error().message;
  EncodedClip doubled = *e;
  doubled.blocks.back() = doubled.blocks.front();
  r = codec.decode(m.skeleton, doubled.header, refs_of(doubled), frames, 0, frames);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("stored twice"), std::string::npos) << r.error().message;
}

TEST(PgaCodec, EmptyAndSingleFrameClips) {
  const PgaCodec codec;
  const io::MotionFile m = load("dataset-1_dash_normal_001.bvh");
  for (std::size_t frames : {std::size_t{0}, std::size_t{1}, std::size_t{2}}) {
    const motion::Clip clip = m.clip.slice(0, frames);
    auto e = codec.encode(m.skeleton, clip, {ErrorTargetKind::kTolerance, 0.1});
    ASSERT_TRUE(e.ok()) << frames << ": " << e.error().message;
    auto d = codec.decode(m.skeleton, e->header, refs_of(*e), frames, 0, frames);
    ASSERT_TRUE(d.ok()) << d.error().message;
    EXPECT_EQ(d->frame_count, frames);
    EXPECT_LE(motion::measure_error(m.skeleton, clip, *d).max_err, 0.1);
  }
}

}  // namespace
}  // namespace mocarc::codec

namespace mocarc::codec {
namespace {

// A still clip has no spread, so d only allows an exact result: steps shrink until symbols
// overflow, which must end in a clear error, not a crash.
TEST(PgaCodec, DistortionTargetOnAStillClipFailsCleanly) {
  const PgaCodec codec;
  const io::MotionFile m = load("dataset-1_dash_normal_001.bvh");
  const motion::Clip still = m.clip.slice(3, 1);
  auto e = codec.encode(m.skeleton, still, {ErrorTargetKind::kDistortion, 5.0});
  if (e.ok()) {
    const auto stats = motion::measure_error(m.skeleton, still, decode_all(codec, m, *e));
    EXPECT_LE(stats.d, 5.0);
  } else {
    EXPECT_EQ(e.error().code, ErrorCode::kToleranceMissed);
  }
}

TEST(PgaCodec, HugeFrameCountWithoutItsBlocksIsCorruptNotAnAllocation) {
  const PgaCodec codec;
  const io::MotionFile m = load("dataset-1_dash_normal_001.bvh");
  auto e = codec.encode(m.skeleton, m.clip, {ErrorTargetKind::kTolerance, 0.5});
  ASSERT_TRUE(e.ok());
  auto r = codec.decode(m.skeleton, e->header, refs_of(*e), std::size_t{1} << 40, 0, std::size_t{1} << 40);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
}

}  // namespace
}  // namespace mocarc::codec
