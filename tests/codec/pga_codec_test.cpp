#include "codec/pga_codec.h"
#include "codec/pose_model.h"
#include "core/blob.h"

#include <gtest/gtest.h>

#include <random>

#include "codec/block_sections.h"
#include "codec/pga/encoder.h"
#include "io/bvh_reader.h"
#include "motion/metrics.h"
#include "support/test_support.h"

namespace mocarc::codec {
namespace {

std::vector<BlockRef> refs_of(const EncodedClip& e) { return block_refs(e); }

motion::Clip decode_all(const Codec& codec, const io::MotionFile& m, const EncodedClip& e) {
  auto d = codec.decode(m.skeleton, e.header, model_refs(e), refs_of(e), m.clip.frame_count, 0,
                        m.clip.frame_count);
  EXPECT_TRUE(d.ok()) << (d.ok() ? "" : d.error().message);
  return std::move(*d);
}

TEST(PgaCodec, MeetsToleranceOnEveryFrame) {
  const PgaCodec codec;
  for (const char* file : {"02_01.bvh", "dataset-1_walk_normal_002.bvh"}) {
    const io::MotionFile m = test::load_data_bvh(file);
    for (double t : {0.05, 0.5}) {
      auto e = codec.encode(m.skeleton, m.clip, {ErrorTargetKind::kTolerance, t});
      ASSERT_TRUE(e.ok()) << e.error().message;
      const auto stats = motion::measure_error(m.skeleton, m.clip, decode_all(codec, m, *e));
      EXPECT_LE(stats.max_err, t) << file;
      EXPECT_NEAR(stats.max_err, e->achieved.max_err, 1e-12);
    }
  }
}

// ACL's shell metric (3 cm: 0.53 CMU units, 3 Bandai centimetres): every frame's shell points
// within the tolerance, which the joint bound alone does not give.
TEST(PgaCodec, MeetsAShellToleranceOnEveryFrame) {
  const PgaCodec codec;
  struct Case {
    const char* file;
    double tolerance, shell;
  };
  for (const auto& [file, t, shell] : {Case{"02_01.bvh", 0.177, 3.0 * 0.45 / 2.54},
                                       Case{"dataset-1_walk_normal_002.bvh", 1.0, 3.0}}) {
    const io::MotionFile m = test::load_data_bvh(file);
    ErrorTarget target{ErrorTargetKind::kTolerance, t};
    target.shell_distance = shell;
    auto e = codec.encode(m.skeleton, m.clip, target);
    ASSERT_TRUE(e.ok()) << e.error().message;
    const motion::Clip decoded = decode_all(codec, m, *e);
    const auto stats = motion::measure_error(m.skeleton, m.clip, decoded, shell);
    EXPECT_LE(stats.metric_max_err, t) << file;
    EXPECT_GT(stats.metric_max_err, 0.5 * t) << file;  // the search uses the budget
    EXPECT_EQ(stats.metric_max_err, e->achieved.metric_max_err) << file;
    EXPECT_EQ(e->achieved.shell_distance, shell) << file;
    for (std::size_t f = 0; f < m.clip.frame_count; f += 5) {
      const auto frame =
          motion::measure_error(m.skeleton, m.clip.slice(f, 1), decoded.slice(f, 1), shell);
      ASSERT_LE(frame.metric_max_err, t) << file << " frame " << f;
    }
    // The joint bound at the same tolerance leaves the shell points further off.
    auto joints = codec.encode(m.skeleton, m.clip, {ErrorTargetKind::kTolerance, t});
    ASSERT_TRUE(joints.ok());
    EXPECT_GT(motion::measure_error(m.skeleton, m.clip, decode_all(codec, m, *joints), shell)
                  .metric_max_err,
              t)
        << file;
  }
}

// A distortion target and a tolerance together: d per clip and the bound on every frame.
TEST(PgaCodec, MeetsADistortionTargetAndAToleranceTogether) {
  const PgaCodec codec;
  const io::MotionFile m = test::load_data_bvh("dataset-1_walk_normal_002.bvh");
  const ErrorTarget alone{ErrorTargetKind::kDistortion, 5.0};
  auto free = codec.encode(m.skeleton, m.clip, alone);
  ASSERT_TRUE(free.ok()) << free.error().message;
  const double loose = free->achieved.max_err;
  ErrorTarget both = alone;
  both.tolerance_cap = 0.4 * loose;
  both.shell_distance = 3.0;
  auto capped = codec.encode(m.skeleton, m.clip, both);
  ASSERT_TRUE(capped.ok()) << capped.error().message;
  const auto stats = motion::measure_error(m.skeleton, m.clip, decode_all(codec, m, *capped), 3.0);
  EXPECT_LE(stats.d, 5.0);
  EXPECT_LE(stats.metric_max_err, both.tolerance_cap);
  EXPECT_TRUE(both.met_by(stats));
  EXPECT_FALSE(
      both.met_by(motion::measure_error(m.skeleton, m.clip, decode_all(codec, m, *free), 3.0)));
}

TEST(PgaCodec, MeetsDistortionTargetAndBeatsTheReferenceThere) {
  const PgaCodec pga;
  const auto reference = make_codec("reference");
  const io::MotionFile m = test::load_data_bvh("05_01.bvh");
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
  const io::MotionFile m = test::load_data_bvh("02_01.bvh");
  auto e = codec.encode(m.skeleton, m.clip, {ErrorTargetKind::kDistortion, 5.0});
  ASSERT_TRUE(e.ok()) << e.error().message;
  auto stats = PgaCodec::inspect(e->header);
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(stats->variant, PgaVariant::kIk);
  EXPECT_EQ(stats->components, 8);
  bool has_end_joints = false;
  for (const auto& b : e->blocks) {
    auto streams = PgaCodec::block_stream_bytes(b.payload);
    ASSERT_TRUE(streams.ok()) << streams.error().message;
    for (const auto& s : *streams) has_end_joints = has_end_joints || s.stream == "end_joints";
  }
  EXPECT_TRUE(has_end_joints);
  const auto measured = motion::measure_error(m.skeleton, m.clip, decode_all(codec, m, *e));
  EXPECT_LE(measured.d, 5.0);
}

TEST(PgaCodec, RangeEqualsSliceOfFullDecode) {
  const PgaCodec codec;
  const io::MotionFile m = test::load_data_bvh("02_01.bvh");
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
    auto part =
        codec.decode(m.skeleton, e->header, model_refs(*e), some, m.clip.frame_count, first, count);
    ASSERT_TRUE(part.ok()) << part.error().message;
    ASSERT_EQ(part->frame_count, count);
    const motion::Clip cut = full.slice(first, count);
    for (std::size_t i = 0; i < cut.rotations.size(); ++i)
      EXPECT_EQ(part->rotations[i].coeffs(), cut.rotations[i].coeffs());
    for (std::size_t i = 0; i < cut.translations.size(); ++i)
      EXPECT_EQ(part->translations[i], cut.translations[i]);
  }
  auto outside =
      codec.decode(m.skeleton, e->header, model_refs(*e), refs_of(*e), m.clip.frame_count, 340, 10);
  ASSERT_FALSE(outside.ok());
  EXPECT_EQ(outside.error().code, ErrorCode::kUsage);
}

TEST(PgaCodec, DecodingIsDeterministic) {
  const PgaCodec codec;
  const io::MotionFile m = test::load_data_bvh("dataset-1_dash_normal_001.bvh");
  auto a = codec.encode(m.skeleton, m.clip, {ErrorTargetKind::kDistortion, 3.0});
  auto b = codec.encode(m.skeleton, m.clip, {ErrorTargetKind::kDistortion, 3.0});
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->header, b->header);
  ASSERT_EQ(a->blocks.size(), b->blocks.size());
  for (std::size_t i = 0; i < a->blocks.size(); ++i)
    EXPECT_EQ(a->blocks[i].payload, b->blocks[i].payload);
}

TEST(PgaCodec, CorruptOrTruncatedBytesAreRejected) {
  PgaOptions options;
  options.block_seconds = 0.5;  // several blocks
  const PgaCodec codec(options);
  io::MotionFile m = test::load_data_bvh("dataset-1_dash_normal_001.bvh");
  auto e = codec.encode(m.skeleton, m.clip, {ErrorTargetKind::kTolerance, 0.5});
  ASSERT_TRUE(e.ok());
  const std::size_t frames = m.clip.frame_count;
  for (std::size_t i = 0; i < e->header.size(); ++i) {
    Bytes bad = e->header;
    bad[i] ^= 0x20;
    auto r = codec.decode(m.skeleton, bad, model_refs(*e), refs_of(*e), frames, 0, frames);
    ASSERT_FALSE(r.ok()) << "header byte " << i;
    EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
  }
  for (std::size_t bi = 0; bi < e->blocks.size(); ++bi) {
    for (std::size_t n = 0; n < e->blocks[bi].payload.size(); n += 3) {
      EncodedClip cut = *e;
      cut.blocks[bi].payload.resize(n);
      auto r =
          codec.decode(m.skeleton, cut.header, model_refs(cut), refs_of(cut), frames, 0, frames);
      ASSERT_FALSE(r.ok()) << "block " << bi << " cut at " << n;
      EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
    }
  }
  EncodedClip missing = *e;
  ASSERT_GE(missing.blocks.size(), 2u) << "the test needs a clip of several blocks";
  missing.blocks.pop_back();
  auto r = codec.decode(m.skeleton, missing.header, model_refs(missing), refs_of(missing), frames,
                        0, frames);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("blocks"), std::string::npos) << r.error().message;
  EncodedClip doubled = *e;
  doubled.blocks.back() = doubled.blocks.front();
  r = codec.decode(m.skeleton, doubled.header, model_refs(doubled), refs_of(doubled), frames, 0,
                   frames);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("stored twice"), std::string::npos) << r.error().message;
}

// Settings outside what the encoder can do are refused by name, never clamped.
TEST(PgaCodec, BadOptionsAreRefusedByName) {
  const io::MotionFile m = test::load_data_bvh("dataset-1_dash_normal_001.bvh");
  EXPECT_TRUE(PgaOptions{}.validate().ok());
  struct Case {
    const char* name;
    void (*spoil)(PgaOptions&);
  };
  const Case cases[] = {
      {"candidate_components", [](PgaOptions& o) { o.candidate_components = {}; }},
      {"candidate_components", [](PgaOptions& o) { o.candidate_components = {0}; }},
      {"tolerance_components", [](PgaOptions& o) { o.tolerance_components = {25}; }},
      {"max_dropped_levels", [](PgaOptions& o) { o.max_dropped_levels = -1; }},
      {"zstd_level", [](PgaOptions& o) { o.zstd_level = 0; }},
      {"search_zstd_level", [](PgaOptions& o) { o.search_zstd_level = 23; }},
      {"chosen_detail_levels", [](PgaOptions& o) { o.chosen_detail_levels = 11; }},
      {"detail_choice_rounds", [](PgaOptions& o) { o.detail_choice_rounds = 0; }},
      {"max_block_frames", [](PgaOptions& o) { o.max_block_frames = 8; }},
      {"block_seconds", [](PgaOptions& o) { o.block_seconds = 0.0; }},
      {"new_model_weight", [](PgaOptions& o) { o.new_model_weight = 1.5; }},
      {"shared_model_fit_ratio", [](PgaOptions& o) { o.shared_model_fit_ratio = 0.9; }},
      {"segmentation", [](PgaOptions& o) { o.segmentation.min_seconds = 200.0; }},
  };
  for (const Case& c : cases) {
    PgaOptions options;
    c.spoil(options);
    const Status valid = options.validate();
    ASSERT_FALSE(valid.ok()) << c.name;
    EXPECT_EQ(valid.error().code, ErrorCode::kUsage);
    EXPECT_NE(valid.error().message.find(c.name), std::string::npos) << valid.error().message;
    auto e = PgaCodec(options).encode(m.skeleton, m.clip, {ErrorTargetKind::kTolerance, 0.5});
    ASSERT_FALSE(e.ok()) << c.name;
    EXPECT_EQ(e.error().message, valid.error().message);
  }
}

TEST(PgaCodec, EmptyAndSingleFrameClips) {
  const PgaCodec codec;
  const io::MotionFile m = test::load_data_bvh("dataset-1_dash_normal_001.bvh");
  for (std::size_t frames : {std::size_t{0}, std::size_t{1}, std::size_t{2}}) {
    const motion::Clip clip = m.clip.slice(0, frames);
    auto e = codec.encode(m.skeleton, clip, {ErrorTargetKind::kTolerance, 0.1});
    ASSERT_TRUE(e.ok()) << frames << ": " << e.error().message;
    auto d = codec.decode(m.skeleton, e->header, model_refs(*e), refs_of(*e), frames, 0, frames);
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
  const io::MotionFile m = test::load_data_bvh("dataset-1_dash_normal_001.bvh");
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
  const io::MotionFile m = test::load_data_bvh("dataset-1_dash_normal_001.bvh");
  auto e = codec.encode(m.skeleton, m.clip, {ErrorTargetKind::kTolerance, 0.5});
  ASSERT_TRUE(e.ok());
  auto r = codec.decode(m.skeleton, e->header, model_refs(*e), refs_of(*e), std::size_t{1} << 40, 0,
                        std::size_t{1} << 40);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
}

}  // namespace
}  // namespace mocarc::codec

namespace mocarc::codec {
namespace {

std::shared_ptr<const SharedPoseModel> offered_model(const EncodedClip& e) {
  EXPECT_FALSE(e.models.empty());
  auto m = make_shared_pose_model(e.models.front().payload, e.models.front().topology_hash);
  EXPECT_TRUE(m.ok());
  return *m;
}

TEST(PgaCodec, NearDuplicateClipReusesAnOfferedModelAndCostsLess) {
  const PgaCodec codec;
  const io::MotionFile m = test::load_data_bvh("dataset-1_walk_normal_002.bvh");
  const std::size_t F = m.clip.frame_count;
  const motion::Clip first = m.clip.slice(0, F - 20);
  const motion::Clip later = m.clip.slice(20, F - 20);
  const ErrorTarget target{ErrorTargetKind::kDistortion, 5.0};
  auto a = codec.encode(m.skeleton, first, target);
  ASSERT_TRUE(a.ok()) << a.error().message;
  ASSERT_EQ(a->models.size(), 1u);
  EXPECT_FALSE(a->models[0].reused);

  auto alone = codec.encode(m.skeleton, later, target);
  auto shared = codec.encode(m.skeleton, later, target, EncodeContext{{offered_model(*a)}});
  ASSERT_TRUE(alone.ok() && shared.ok());
  ASSERT_EQ(shared->models.size(), 1u);
  EXPECT_TRUE(shared->models[0].reused);
  EXPECT_EQ(shared->models[0].content_hash, a->models[0].content_hash);
  auto size = [](const EncodedClip& e, bool with_models) {
    std::size_t n = e.header.size();
    for (const auto& b : e.blocks) n += b.payload.size();
    if (with_models)
      for (const auto& md : e.models) n += md.payload.size();
    return n;
  };
  EXPECT_LT(size(*shared, false), size(*alone, true));
  auto d = codec.decode(m.skeleton, shared->header, model_refs(*shared), block_refs(*shared),
                        later.frame_count, 0, later.frame_count);
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_LE(motion::measure_error(m.skeleton, later, *d).d, 5.0);
}

// Every offered model the encoder tries competes on bytes: offered together, both tried, the
// cheaper one is kept; by default the near one, which fits best by the cheap statistic, is kept;
// with no trials allowed, the segment keeps a model of its own.
TEST(PgaCodec, TheCheapestOfTheOfferedModelsIsKept) {
  const io::MotionFile walk = test::load_data_bvh("dataset-1_walk_normal_002.bvh");
  const io::MotionFile dash = test::load_data_bvh("dataset-1_dash_normal_001.bvh");
  const std::size_t F = walk.clip.frame_count;
  const motion::Clip first = walk.clip.slice(0, F - 20);
  const motion::Clip later = walk.clip.slice(20, F - 20);
  const ErrorTarget target{ErrorTargetKind::kDistortion, 5.0};
  const PgaCodec codec;
  auto near = codec.encode(walk.skeleton, first, target);
  auto other = codec.encode(dash.skeleton, dash.clip, target);
  ASSERT_TRUE(near.ok() && other.ok());
  const auto near_model = offered_model(*near), other_model = offered_model(*other);
  auto stored = [](const EncodedClip& e) {
    std::size_t n = e.header.size();
    for (const auto& b : e.blocks) n += b.payload.size();
    return n;
  };
  auto with_near = codec.encode(walk.skeleton, later, target, EncodeContext{{near_model}});
  auto with_other = codec.encode(walk.skeleton, later, target, EncodeContext{{other_model}});
  PgaOptions two;
  two.shared_model_trials = 2;
  two.shared_model_fit_ratio = 1e9;  // the dash model fits far worse: try it all the same
  auto with_both =
      PgaCodec(two).encode(walk.skeleton, later, target, EncodeContext{{other_model, near_model}});
  auto fitting_best =
      codec.encode(walk.skeleton, later, target, EncodeContext{{other_model, near_model}});
  ASSERT_TRUE(with_near.ok() && with_other.ok() && with_both.ok() && fitting_best.ok());
  ASSERT_EQ(fitting_best->models.size(), 1u);
  EXPECT_EQ(fitting_best->models[0].content_hash, near->models[0].content_hash);
  ASSERT_EQ(with_other->models.size(), 1u);
  EXPECT_TRUE(with_other->models[0].reused);  // the same topology: the dash model is tried too
  EXPECT_NE(stored(*with_near), stored(*with_other));
  ASSERT_EQ(with_both->models.size(), 1u);
  EXPECT_TRUE(with_both->models[0].reused);
  EXPECT_EQ(stored(*with_both), std::min(stored(*with_near), stored(*with_other)));

  PgaOptions none;
  none.shared_model_trials = 0;
  auto own =
      PgaCodec(none).encode(walk.skeleton, later, target, EncodeContext{{other_model, near_model}});
  ASSERT_TRUE(own.ok());
  ASSERT_EQ(own->models.size(), 1u);
  EXPECT_FALSE(own->models[0].reused);
}

TEST(PgaCodec, ModelsOfAnotherTopologyAreNotOffered) {
  const PgaCodec codec;
  const io::MotionFile bandai = test::load_data_bvh("dataset-1_walk_normal_002.bvh");
  const io::MotionFile cmu = test::load_data_bvh("02_01.bvh");
  auto a = codec.encode(bandai.skeleton, bandai.clip, {ErrorTargetKind::kDistortion, 5.0});
  ASSERT_TRUE(a.ok());
  auto b = codec.encode(cmu.skeleton, cmu.clip, {ErrorTargetKind::kDistortion, 5.0},
                        EncodeContext{{offered_model(*a)}});
  ASSERT_TRUE(b.ok()) << b.error().message;
  for (const auto& md : b->models) {
    EXPECT_FALSE(md.reused);
    EXPECT_NE(md.content_hash, a->models[0].content_hash);
  }
}

TEST(PgaCodec, MissingOrAlteredModelsAreCorrupt) {
  const PgaCodec codec;
  const io::MotionFile m = test::load_data_bvh("dataset-1_dash_normal_001.bvh");
  auto e = codec.encode(m.skeleton, m.clip, {ErrorTargetKind::kTolerance, 0.5});
  ASSERT_TRUE(e.ok());
  const std::size_t F = m.clip.frame_count;
  auto none = codec.decode(m.skeleton, e->header, {}, block_refs(*e), F, 0, F);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(none.error().message.find("missing"), std::string::npos) << none.error().message;
  EncodedClip altered = *e;
  altered.models[0].payload[altered.models[0].payload.size() / 2] ^= 4;
  auto bad = codec.decode(m.skeleton, e->header, model_refs(altered), block_refs(*e), F, 0, F);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code, ErrorCode::kCorrupt);
}

TEST(PgaCodec, SegmentedClipDecodesSeamlesslyAcrossItsBoundary) {
  PgaOptions options;
  options.segmentation.min_seconds = 1.0;
  options.segmentation.max_seconds = 1.5;  // forces a cut in a 2.9 s clip
  const PgaCodec codec(options);
  const io::MotionFile m = test::load_data_bvh("02_01.bvh");
  const ErrorTarget target{ErrorTargetKind::kTolerance, 0.1};
  auto e = codec.encode(m.skeleton, m.clip, target);
  ASSERT_TRUE(e.ok()) << e.error().message;
  ASSERT_GE(e->segments.size(), 2u);
  const std::size_t F = m.clip.frame_count;
  std::size_t next = 0;
  for (const auto& s : e->segments) {
    EXPECT_EQ(s.first_frame, next);
    next += s.frame_count;
  }
  EXPECT_EQ(next, F);
  const motion::Clip full = decode_all(codec, m, *e);
  EXPECT_LE(motion::measure_error(m.skeleton, m.clip, full).max_err, 0.1);
  // A range across the first boundary equals the same frames of the full decode.
  const std::size_t boundary = e->segments[1].first_frame;
  auto part =
      codec.decode(m.skeleton, e->header, model_refs(*e), block_refs(*e), F, boundary - 5, 10);
  ASSERT_TRUE(part.ok()) << part.error().message;
  const motion::Clip cut = full.slice(boundary - 5, 10);
  for (std::size_t i = 0; i < cut.rotations.size(); ++i)
    EXPECT_EQ(part->rotations[i].coeffs(), cut.rotations[i].coeffs());
}

}  // namespace
}  // namespace mocarc::codec

namespace mocarc::codec {
namespace {

std::size_t total_bytes(const EncodedClip& e) {
  std::size_t bytes = e.header.size();
  for (const EncodedBlock& b : e.blocks) bytes += b.payload.size();
  for (const EncodedModel& m : e.models) bytes += m.payload.size();
  return bytes;
}

TEST(PgaCodec, RaisingStepsJointByJointShrinksAndKeepsTheTolerance) {
  PgaOptions plain;
  plain.refine_steps = false;
  const PgaCodec unrefined(plain);
  const PgaCodec refined;  // the default raises steps joint by joint
  for (const auto& [file, t] :
       {std::pair{"02_01.bvh", 0.177}, std::pair{"dataset-1_walk_normal_002.bvh", 1.0}}) {
    const io::MotionFile m = test::load_data_bvh(file);
    const ErrorTarget target{ErrorTargetKind::kTolerance, t};
    auto before = unrefined.encode(m.skeleton, m.clip, target);
    auto after = refined.encode(m.skeleton, m.clip, target);
    ASSERT_TRUE(before.ok() && after.ok()) << file;
    EXPECT_LT(total_bytes(*after), total_bytes(*before)) << file;
    const auto stats = motion::measure_error(m.skeleton, m.clip, decode_all(refined, m, *after));
    EXPECT_LE(stats.max_err, t) << file;
  }
}

// Each joint coded under its parent as decoded: an ancestor's error then moves the points below
// it by a bone's length rather than by their whole reach, so under a tight tolerance on ACL's
// shell the clip codes smaller, every frame within, for the same decoder.
TEST(PgaCodec, CodingEachJointUnderItsDecodedParentShrinksAndKeepsEveryFrameWithin) {
  PgaOptions uncompensated_options;
  uncompensated_options.compensate_ancestors = false;
  const PgaCodec uncompensated(uncompensated_options);
  const PgaCodec compensated;
  ASSERT_TRUE(PgaOptions{}.compensate_ancestors);
  // 02_01 in CMU units at 0.01 cm on a 3 cm shell (the units are 0.45 in): 6.7% smaller
  // measured, every stage (rate search, step refinement, detail choice) compensating.
  const double unit_cm = 2.54 / 0.45;
  const io::MotionFile m = test::load_data_bvh("02_01.bvh");
  const ErrorTarget target{ErrorTargetKind::kTolerance, 0.01 / unit_cm, 3.0 / unit_cm};
  auto before = uncompensated.encode(m.skeleton, m.clip, target);
  auto after = compensated.encode(m.skeleton, m.clip, target);
  ASSERT_TRUE(before.ok() && after.ok());
  EXPECT_LT(total_bytes(*after), 0.98 * static_cast<double>(total_bytes(*before)));
  const motion::Clip decoded = decode_all(compensated, m, *after);
  const motion::ErrorMeter meter(m.skeleton, m.clip, target.shell_distance);
  const double reached = meter.measure(decoded).metric_max_err;
  EXPECT_LE(reached, target.value);
  // The encoder's own decode, whose error it reports, is the decoder's.
  EXPECT_EQ(after->achieved.metric_max_err, reached);
}

// Where the tolerance is coarse against the shell, compensation is not tried (it measured larger,
// at several times the encode time): the bytes are those without it.
TEST(PgaCodec, CompensationIsNotTriedUnderACoarseTolerance) {
  PgaOptions uncompensated_options;
  uncompensated_options.compensate_ancestors = false;
  const PgaCodec uncompensated(uncompensated_options);
  const PgaCodec compensated;
  const double unit_cm = 2.54 / 0.45;
  const io::MotionFile m = test::load_data_bvh("02_01.bvh");
  // 1 cm on a 3 cm shell: past pga::kCompensatedToleranceShare of the shell.
  ASSERT_GT(1.0 / 3.0, pga::kCompensatedToleranceShare);
  const ErrorTarget target{ErrorTargetKind::kTolerance, 1.0 / unit_cm, 3.0 / unit_cm};
  auto plain = uncompensated.encode(m.skeleton, m.clip, target);
  auto tried = compensated.encode(m.skeleton, m.clip, target);
  ASSERT_TRUE(plain.ok() && tried.ok());
  EXPECT_EQ(total_bytes(*tried), total_bytes(*plain));
}

TEST(PgaCodec, ChoosingFineDetailsPerFrameShrinksAndKeepsEveryFrameWithin) {
  PgaOptions rounded_options;
  rounded_options.chosen_detail_levels = 0;
  const PgaCodec rounded(rounded_options);
  const PgaCodec chosen;  // the default chooses the finest levels' symbols frame by frame
  ASSERT_GT(PgaOptions{}.chosen_detail_levels, 0);
  // The largest share of the rounded size each clip may keep: 120 fps CMU frames differ little
  // from their neighbours' interpolation (it measured 0.73 for 02_01), 30 fps Bandai ones more
  // (0.95).
  struct Case {
    const char* file;
    double tolerance;
    double share;
  };
  for (const auto& [file, t, share] :
       {Case{"02_01.bvh", 0.177, 0.8}, Case{"dataset-1_walk_normal_002.bvh", 1.0, 0.99}}) {
    const io::MotionFile m = test::load_data_bvh(file);
    const ErrorTarget target{ErrorTargetKind::kTolerance, t};
    auto before = rounded.encode(m.skeleton, m.clip, target);
    auto after = chosen.encode(m.skeleton, m.clip, target);
    ASSERT_TRUE(before.ok() && after.ok()) << file;
    EXPECT_LT(total_bytes(*after), share * static_cast<double>(total_bytes(*before))) << file;
    const motion::Clip decoded = decode_all(chosen, m, *after);
    EXPECT_LE(motion::measure_error(m.skeleton, m.clip, decoded).max_err, t) << file;
    for (std::size_t f = 0; f < m.clip.frame_count; f += 7) {
      const auto frame = motion::measure_error(m.skeleton, m.clip.slice(f, 1), decoded.slice(f, 1));
      EXPECT_LE(frame.max_err, t) << file << " frame " << f;
    }
  }
}

// Rounds of moves find room that one pass leaves: a move can lower the frame's error.
TEST(PgaCodec, RoundsOfDetailMovesShrinkMoreThanOneAndKeepEveryFrameWithin) {
  PgaOptions one_round;
  one_round.detail_choice_rounds = 1;
  const PgaCodec single(one_round);
  const PgaCodec rounds;
  ASSERT_GT(PgaOptions{}.detail_choice_rounds, 1);
  const io::MotionFile m = test::load_data_bvh("02_01.bvh");
  const ErrorTarget target{ErrorTargetKind::kTolerance, 0.177};
  auto once = single.encode(m.skeleton, m.clip, target);
  auto more = rounds.encode(m.skeleton, m.clip, target);
  ASSERT_TRUE(once.ok() && more.ok());
  // It measured 0.89 of the single round's bytes.
  EXPECT_LT(total_bytes(*more), 0.95 * static_cast<double>(total_bytes(*once)));
  const motion::Clip decoded = decode_all(rounds, m, *more);
  for (std::size_t f = 0; f < m.clip.frame_count; ++f) {
    const auto frame = motion::measure_error(m.skeleton, m.clip.slice(f, 1), decoded.slice(f, 1));
    ASSERT_LE(frame.max_err, 0.177) << "frame " << f;
  }
}

// Joints of one or two rotation channels have their rotations projected on what the channels
// can express: the choice must judge the projected rotation, as the decoder builds it.
TEST(PgaCodec, ChoosingFineDetailsOnJointsOfOneOrTwoChannelsKeepsEveryFrameWithin) {
  std::string text =
      "HIERARCHY\nROOT hips\n{\nOFFSET 0 0 0\n"
      "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
      "JOINT spine\n{\nOFFSET 0 10 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
      "JOINT elbow\n{\nOFFSET 0 25 0\nCHANNELS 1 Xrotation\n"
      "JOINT wrist\n{\nOFFSET 0 20 0\nCHANNELS 2 Zrotation Xrotation\n"
      "End Site\n{\nOFFSET 0 8 0\n}\n}\n}\n}\n}\nMOTION\nFrames: 240\nFrame Time: 0.0083333\n";
  std::mt19937 rng(5);
  std::normal_distribution<double> jitter(0.0, 0.05);
  for (int f = 0; f < 240; ++f) {
    const double t = f / 120.0;
    const double v[12] = {3 * std::sin(t),           90 + std::cos(2 * t), 2 * t,
                          5 * std::sin(3 * t),       4 * std::cos(t),      10 * t,
                          20 * std::sin(2 * t),      10 * std::cos(3 * t), 5 * std::sin(t),
                          45 + 30 * std::sin(4 * t), 15 * std::sin(5 * t), 25 * std::cos(4 * t)};
    for (double x : v) text += std::to_string(x + jitter(rng)) + " ";
    text += "\n";
  }
  auto m = io::read_bvh(text, "subsets.bvh");
  ASSERT_TRUE(m.ok()) << m.error().message;
  ASSERT_EQ(m->skeleton.rotation_order(2).count, 1);  // elbow
  ASSERT_EQ(m->skeleton.rotation_order(3).count, 2);  // wrist
  PgaOptions rounded_options;
  rounded_options.chosen_detail_levels = 0;
  const PgaCodec rounded(rounded_options);
  const PgaCodec chosen;
  const double t = 0.3;
  auto before = rounded.encode(m->skeleton, m->clip, {ErrorTargetKind::kTolerance, t});
  auto after = chosen.encode(m->skeleton, m->clip, {ErrorTargetKind::kTolerance, t});
  ASSERT_TRUE(before.ok() && after.ok());
  EXPECT_LT(total_bytes(*after), total_bytes(*before));
  const motion::Clip decoded = decode_all(chosen, *m, *after);
  for (std::size_t f = 0; f < m->clip.frame_count; ++f) {
    const auto frame = motion::measure_error(m->skeleton, m->clip.slice(f, 1), decoded.slice(f, 1));
    ASSERT_LE(frame.max_err, t) << "frame " << f;
  }
}

// The payload of a clip's header blob, which must be of the current format.
Bytes header_payload(const EncodedClip& e) {
  static_assert(kPgaFormatVersion == 8);
  auto opened = open_blob(e.header, BlobKind::kPgaHeader, kPgaFormatVersion, "test");
  EXPECT_TRUE(opened.ok());
  if (!opened) return {};
  EXPECT_EQ(opened->format_version, kPgaFormatVersion);
  return Bytes(opened->payload.begin(), opened->payload.end());
}

// Each residual axis step is stored as an eighth-octave exponent over a base step; the header's
// last bytes are the last segment's exponents, then the Euler anchors, here none: one byte 0.
TEST(PgaCodec, ResidualStepExponentsArePerAxisAndCheckedOnRead) {
  const PgaCodec codec;
  io::MotionFile m = test::load_data_bvh("02_01.bvh");
  m.clip.euler_anchors.clear();
  auto e = codec.encode(m.skeleton, m.clip, {ErrorTargetKind::kTolerance, 0.177});
  ASSERT_TRUE(e.ok()) << e.error().message;
  Bytes payload = header_payload(*e);
  ASSERT_FALSE(payload.empty());
  ASSERT_EQ(payload.back(), 0);
  payload.pop_back();
  // The exponents, read back from the end: a varint ends on a byte below 0x80.
  std::size_t governed = 0;
  for (int j = 1; j < m.skeleton.joint_count(); ++j) {
    if (m.skeleton.rotation_order(j).count > 0) ++governed;
  }
  std::vector<std::uint64_t> exponents;
  std::size_t end = payload.size();
  while (exponents.size() < 3 * governed) {
    ASSERT_GT(end, 0u);
    std::size_t begin = end - 1;
    while (begin > 0 && payload[begin - 1] >= 0x80) --begin;
    std::uint64_t v = 0;
    for (std::size_t i = end; i-- > begin;) v = (v << 7) | (payload[i] & 0x7f);
    exponents.push_back(v);
    end = begin;
  }
  // Not every joint ends with one step on all three axes.
  bool differ = false;
  for (std::size_t i = 0; i < exponents.size(); i += 3) {
    differ = differ || exponents[i] != exponents[i + 1] || exponents[i] != exponents[i + 2];
  }
  EXPECT_TRUE(differ);
  // An exponent past 255 (here 257, two varint bytes) is refused with a message, not used.
  std::size_t last = payload.size() - 1;
  while (last > 0 && payload[last - 1] >= 0x80) --last;
  Bytes bad(payload.begin(), payload.begin() + static_cast<std::ptrdiff_t>(last));
  bad.push_back(0x81);
  bad.push_back(0x02);
  bad.push_back(0);  // no anchors
  const Bytes header = frame_blob(BlobKind::kPgaHeader, kPgaFormatVersion, ByteView(bad));
  const std::size_t frames = m.clip.frame_count;
  auto r = codec.decode(m.skeleton, header, model_refs(*e), refs_of(*e), frames, 0, frames);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(r.error().message.find("exponent 257"), std::string::npos) << r.error().message;
}

// A decode of hostile bytes ends in every frame or in a corrupt error; true for the error.
bool refused_as_corrupt(const Result<motion::Clip>& r, std::size_t frames) {
  if (r.ok()) {
    EXPECT_EQ(r->frame_count, frames);
    return false;
  }
  EXPECT_EQ(r.error().code, ErrorCode::kCorrupt) << r.error().message;
  return true;
}

// The checksum turns away a flipped byte before the parser sees it; here every mutation is
// framed again with a good checksum, so the header parser itself meets hostile bytes. Each
// decode must end in frames or a corrupt error, never a crash or a hang.
TEST(PgaCodec, HeaderParserSurvivesMutatedHeadersUnderAGoodChecksum) {
  const PgaCodec codec;
  const io::MotionFile m = test::load_data_bvh("dataset-1_dash_normal_001.bvh");
  auto e = codec.encode(m.skeleton, m.clip, {ErrorTargetKind::kTolerance, 0.5});
  ASSERT_TRUE(e.ok()) << e.error().message;
  const Bytes payload = header_payload(*e);
  ASSERT_FALSE(payload.empty());
  const std::size_t frames = m.clip.frame_count;
  std::mt19937 rng(7);
  int refused = 0;
  for (int trial = 0; trial < 400; ++trial) {
    Bytes bad = payload;
    const int edits = 1 + static_cast<int>(rng() % 3);
    for (int i = 0; i < edits; ++i) test::mutate_bytes(bad, rng);
    const Bytes header = frame_blob(BlobKind::kPgaHeader, kPgaFormatVersion, ByteView(bad));
    refused += refused_as_corrupt(
        codec.decode(m.skeleton, header, model_refs(*e), refs_of(*e), frames, 0, frames), frames);
  }
  EXPECT_GT(refused, 300);  // most mutations break the layout
}

// Where the modelled code is smallest, a section holds it (mode 2 in the low two bits of its
// head). At 1 cm the residual sections of a CMU clip are long and mostly zero.
TEST(PgaCodec, CurrentBlocksCodeLongSectionsContextModelled) {
  const PgaCodec codec;
  const io::MotionFile m = test::load_data_bvh("02_01.bvh");
  auto e = codec.encode(m.skeleton, m.clip, {ErrorTargetKind::kTolerance, 0.177});
  ASSERT_TRUE(e.ok()) << e.error().message;
  std::array<int, 4> modes = {0, 0, 0, 0};
  for (const EncodedBlock& block : e->blocks) {
    auto opened = open_blob(block.payload, BlobKind::kPgaBlock, kPgaFormatVersion, "test");
    ASSERT_TRUE(opened.ok());
    EXPECT_EQ(opened->format_version, 8);
    test::count_section_modes(block.payload, modes);
  }
  EXPECT_GT(modes[2], 0);
  EXPECT_EQ(modes[3], 0);
  const auto stats = motion::measure_error(m.skeleton, m.clip, decode_all(codec, m, *e));
  EXPECT_LE(stats.max_err, 0.177);
}

// Mutates one block payload of `e` per trial (a byte replaced, or the payload cut short), frames
// it again with a good checksum and decodes; returns how many decodes were corrupt errors (the
// others must give every frame).
int refused_mutated_blocks(const PgaCodec& codec, const io::MotionFile& m, const EncodedClip& e,
                           int trials, std::uint32_t seed) {
  const std::size_t frames = m.clip.frame_count;
  std::mt19937 rng(seed);
  int refused = 0;
  for (int trial = 0; trial < trials; ++trial) {
    EncodedClip bad = e;
    EncodedBlock& block = bad.blocks[rng() % bad.blocks.size()];
    auto opened = open_blob(block.payload, BlobKind::kPgaBlock, kPgaFormatVersion, "test");
    EXPECT_TRUE(opened.ok());
    if (!opened) return refused;
    Bytes body(opened->payload.begin(), opened->payload.end());
    const std::size_t at = rng() % body.size();
    if (rng() % 2 == 0) {
      body[at] = static_cast<std::uint8_t>(rng());
    } else {
      body.resize(at);
    }
    block.payload = frame_blob(BlobKind::kPgaBlock, opened->format_version, ByteView(body));
    refused += refused_as_corrupt(
        codec.decode(m.skeleton, bad.header, model_refs(bad), refs_of(bad), frames, 0, frames),
        frames);
  }
  return refused;
}

// The same for the block parser: every block's payload mutated and framed again.
TEST(PgaCodec, BlockParserSurvivesMutatedBlocksUnderAGoodChecksum) {
  PgaOptions options;
  options.block_seconds = 0.5;  // several blocks
  const PgaCodec codec(options);
  const io::MotionFile m = test::load_data_bvh("dataset-1_dash_normal_001.bvh");
  auto e = codec.encode(m.skeleton, m.clip, {ErrorTargetKind::kTolerance, 0.5});
  ASSERT_TRUE(e.ok()) << e.error().message;
  EXPECT_GT(refused_mutated_blocks(codec, m, *e, 400, 11), 100);
}

// And blocks whose long sections are context-modelled (see above): the range decoder
// meets the mutated bytes. A changed byte there decodes to other symbols, so fewer mutations are
// refused; cutting a block short still is.
TEST(PgaCodec, ModelledSectionsSurviveMutatedBlocksUnderAGoodChecksum) {
  const PgaCodec codec;
  const io::MotionFile m = test::load_data_bvh("02_01.bvh");
  auto e = codec.encode(m.skeleton, m.clip, {ErrorTargetKind::kTolerance, 0.177});
  ASSERT_TRUE(e.ok()) << e.error().message;
  EXPECT_GT(refused_mutated_blocks(codec, m, *e, 300, 12), 50);
}

}  // namespace
}  // namespace mocarc::codec
