#include "codec/reference_codec.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "codec/codec.h"
#include "core/blob.h"
#include "io/bvh_reader.h"
#include "motion/kinematics.h"
#include "motion/pose_channels.h"
#include "support/test_support.h"

namespace mocarc::codec {
namespace {

using C = motion::ChannelType;

ErrorTarget tolerance(double t) { return {ErrorTargetKind::kTolerance, t}; }
ErrorTarget distortion(double d) { return {ErrorTargetKind::kDistortion, d}; }

// root (6) -> spine -> neck (End Site), spine -> arm (2 rotations) -> hand (End Site);
// root -> leg -> foot (1 rotation, End Site).
motion::Skeleton small_skeleton() {
  motion::Skeleton s;
  s.joints.push_back(
      {"root",
       -1,
       {0, 0, 0},
       {C::kXposition, C::kYposition, C::kZposition, C::kZrotation, C::kYrotation, C::kXrotation},
       std::nullopt});
  s.joints.push_back(
      {"spine", 0, {0, 10, 0}, {C::kZrotation, C::kYrotation, C::kXrotation}, std::nullopt});
  s.joints.push_back({"neck",
                      1,
                      {0, 8, 0},
                      {C::kXrotation, C::kYrotation, C::kZrotation},
                      Eigen::Vector3d(0, 3, 0)});
  s.joints.push_back({"arm", 1, {4, 6, 0}, {C::kYrotation, C::kZrotation}, std::nullopt});
  s.joints.push_back({"hand",
                      3,
                      {5, 0, 0},
                      {C::kZrotation, C::kXrotation, C::kYrotation},
                      Eigen::Vector3d(2, 0, 0)});
  s.joints.push_back(
      {"leg", 0, {2, -1, 0}, {C::kZrotation, C::kXrotation, C::kYrotation}, std::nullopt});
  s.joints.push_back({"foot", 5, {0, -9, 0}, {C::kXrotation}, Eigen::Vector3d(0, -9, 1)});
  return s;
}

// Smooth motion; channels listed in `still` keep one value on every frame.
motion::Clip synthetic_clip(const motion::Skeleton& s, std::size_t frames,
                            const std::vector<int>& still = {}) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int channels = s.channel_count();
  std::vector<double> rows(frames * channels);
  for (int c = 0; c < channels; ++c) {
    const bool is_still = std::find(still.begin(), still.end(), c) != still.end();
    const double amplitude = c < 3 ? 20.0 : 30 + 40 * u(rng);
    const double w = 0.01 + 0.05 * u(rng), phase = 6.28 * u(rng), bias = 20 * (u(rng) - 0.5);
    for (std::size_t f = 0; f < frames; ++f) {
      rows[f * channels + c] = is_still ? bias : bias + amplitude * std::sin(w * f + phase);
    }
  }
  return motion::clip_from_rows(s, 1.0 / 120, rows, frames);
}

ReferenceOptions small_blocks() {
  ReferenceOptions options;
  options.block_frames = 8;
  return options;
}

struct Sizes {
  double pose_rms = 0.0;    // RMS distance of frame 0's points from their centroid
  double spread_rms = 0.0;  // ||A - E(A)||_F / sqrt(frames * points)
};

Sizes sizes_of(const motion::Skeleton& s, const motion::Clip& clip) {
  const motion::ForwardKinematics fk(s);
  const std::vector<Eigen::Vector3d> x = fk.all_positions(clip);
  const std::size_t points = fk.point_count();
  Sizes sizes;
  if (clip.frame_count == 0 || points == 0) return sizes;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (std::size_t p = 0; p < points; ++p) centroid += x[p] / static_cast<double>(points);
  for (std::size_t p = 0; p < points; ++p) sizes.pose_rms += (x[p] - centroid).squaredNorm();
  sizes.pose_rms = std::sqrt(sizes.pose_rms / static_cast<double>(points));
  for (std::size_t p = 0; p < points; ++p) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (std::size_t f = 0; f < clip.frame_count; ++f) mean += x[f * points + p];
    mean /= static_cast<double>(clip.frame_count);
    for (std::size_t f = 0; f < clip.frame_count; ++f) {
      sizes.spread_rms += (x[f * points + p] - mean).squaredNorm();
    }
  }
  sizes.spread_rms = std::sqrt(sizes.spread_rms / static_cast<double>(clip.frame_count * points));
  return sizes;
}

std::vector<BlockRef> refs_of(const EncodedClip& e) {
  std::vector<BlockRef> refs;
  for (const EncodedBlock& b : e.blocks) {
    refs.push_back({b.stream, b.first_frame, b.frame_count, ByteView(b.payload)});
  }
  return refs;
}

std::size_t stored_bytes(const EncodedClip& e) {
  std::size_t n = e.header.size();
  for (const EncodedBlock& b : e.blocks) n += b.payload.size();
  return n;
}

std::size_t block_bytes(const EncodedClip& e) { return stored_bytes(e) - e.header.size(); }

Result<motion::Clip> decode_all(const ReferenceCodec& codec, const motion::Skeleton& s,
                                const EncodedClip& e, std::size_t frames) {
  const std::vector<BlockRef> refs = refs_of(e);
  return codec.decode(s, ByteView(e.header), refs, frames, 0, frames);
}

// Bit-exact equality of two clips' frames.
void expect_same_frames(const motion::Clip& a, std::size_t a_first, const motion::Clip& b,
                        std::size_t count) {
  ASSERT_GE(a.frame_count, a_first + count);
  ASSERT_EQ(b.frame_count, count);
  for (std::size_t f = 0; f < count; ++f) {
    for (int j = 0; j < a.joint_count; ++j) {
      ASSERT_EQ(a.frame_rotations(a_first + f)[j].coeffs(), b.frame_rotations(f)[j].coeffs())
          << "frame " << a_first + f << " joint " << j;
    }
    for (std::size_t k = 0; k < a.translated_joints.size(); ++k) {
      ASSERT_EQ(a.frame_translations(a_first + f)[k], b.frame_translations(f)[k]);
    }
  }
}

class ReferenceOn0201 : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    Result<io::MotionFile> file = io::read_bvh_file(test::data_file("02_01.bvh").string());
    ASSERT_TRUE(file.ok()) << file.error().message;
    file_ = new io::MotionFile(std::move(file.value()));
  }
  static void TearDownTestSuite() {
    delete file_;
    file_ = nullptr;
  }
  static const io::MotionFile& file() { return *file_; }
  static io::MotionFile* file_;
};
io::MotionFile* ReferenceOn0201::file_ = nullptr;

TEST_F(ReferenceOn0201, MeetsEveryToleranceOnEveryFrame) {
  const ReferenceCodec codec;
  const std::size_t frames = file().clip.frame_count;
  ASSERT_GT(frames, 256u);  // several blocks
  const double raw_f32_bytes = 4.0 * file().source_channel_count * frames;
  std::size_t previous_size = SIZE_MAX;
  for (double t : {0.01, 0.1, 1.0}) {
    Result<EncodedClip> e = codec.encode(file().skeleton, file().clip, tolerance(t));
    ASSERT_TRUE(e.ok()) << e.error().message;
    EXPECT_EQ(e->codec, "reference");
    EXPECT_EQ(e->blocks.size(), (frames + 255) / 256);
    Result<motion::Clip> d = decode_all(codec, file().skeleton, *e, frames);
    ASSERT_TRUE(d.ok()) << d.error().message;
    const motion::ErrorStats stats = motion::measure_error(file().skeleton, file().clip, *d);
    EXPECT_LE(stats.max_err, t);
    EXPECT_EQ(stats.max_err, e->achieved.max_err);
    EXPECT_EQ(stats.d, e->achieved.d);
    // The rate search uses the budget: the bound alone would sit far below it.
    EXPECT_GT(stats.max_err, t / 2);
    EXPECT_LT(stored_bytes(*e), previous_size);
    previous_size = stored_bytes(*e);
    std::printf(
        "[ figures  ] 02_01 tolerance %g: %zu frames, header %zu B, blocks %zu B, ratio "
        "1:%.1f, max_err %.4g, mean_err %.3g, d %.3g\n",
        t, frames, e->header.size(), block_bytes(*e), raw_f32_bytes / stored_bytes(*e),
        stats.max_err, stats.mean_err, stats.d);
  }
}

TEST_F(ReferenceOn0201, MeetsAShellToleranceAndBothTargets) {
  const ReferenceCodec codec;
  const std::size_t frames = file().clip.frame_count;
  const double shell = 3.0 * 0.45 / 2.54;  // 3 cm in CMU units
  ErrorTarget on_shell = tolerance(0.1);
  on_shell.shell_distance = shell;
  ErrorTarget both = distortion(5.0);
  both.tolerance_cap = 0.1;
  both.shell_distance = shell;
  for (const ErrorTarget& target : {on_shell, both}) {
    Result<EncodedClip> e = codec.encode(file().skeleton, file().clip, target);
    ASSERT_TRUE(e.ok()) << e.error().message;
    Result<motion::Clip> d = decode_all(codec, file().skeleton, *e, frames);
    ASSERT_TRUE(d.ok()) << d.error().message;
    const motion::ErrorStats stats = motion::measure_error(file().skeleton, file().clip, *d, shell);
    EXPECT_LE(stats.metric_max_err, 0.1) << target.describe();
    EXPECT_GT(stats.metric_max_err, 0.1 / 4) << target.describe();
    EXPECT_EQ(stats.metric_max_err, e->achieved.metric_max_err) << target.describe();
    EXPECT_LE(stats.d, 5.0);
  }
}

TEST_F(ReferenceOn0201, MeetsDistortionTargets) {
  const ReferenceCodec codec;
  const std::size_t frames = file().clip.frame_count;
  for (double target : {0.5, 2.0, 5.1}) {
    Result<EncodedClip> e = codec.encode(file().skeleton, file().clip, distortion(target));
    ASSERT_TRUE(e.ok()) << e.error().message;
    Result<motion::Clip> d = decode_all(codec, file().skeleton, *e, frames);
    ASSERT_TRUE(d.ok()) << d.error().message;
    const motion::ErrorStats stats = motion::measure_error(file().skeleton, file().clip, *d);
    EXPECT_LE(stats.d, target);
    EXPECT_GT(stats.d, target / 2);
    EXPECT_EQ(stats.d, e->achieved.d);
    std::printf("[ figures  ] 02_01 d %g: ratio 1:%.1f, d %.3g, max_err %.3g\n", target,
                4.0 * file().source_channel_count * frames / stored_bytes(*e), stats.d,
                stats.max_err);
  }
}

TEST_F(ReferenceOn0201, RangesDecodedAloneEqualTheFullDecode) {
  const ReferenceCodec codec;
  const std::size_t frames = file().clip.frame_count;
  Result<EncodedClip> e = codec.encode(file().skeleton, file().clip, tolerance(0.01));
  ASSERT_TRUE(e.ok()) << e.error().message;
  Result<motion::Clip> full = decode_all(codec, file().skeleton, *e, frames);
  ASSERT_TRUE(full.ok());
  const std::vector<BlockRef> all = refs_of(*e);
  const std::pair<std::size_t, std::size_t> ranges[] = {
      {0, 1},      {255, 2}, {256, frames - 256}, {100, 200}, {frames - 1, 1},
      {0, frames}, {7, 0},   {frames, 0}};
  for (auto [first, count] : ranges) {
    SCOPED_TRACE("range " + std::to_string(first) + "+" + std::to_string(count));
    // Only the blocks that overlap the range are passed.
    std::vector<BlockRef> overlapping;
    for (const BlockRef& b : all) {
      if (b.first_frame < first + count && first < b.first_frame + b.frame_count) {
        overlapping.push_back(b);
      }
    }
    Result<motion::Clip> part =
        codec.decode(file().skeleton, ByteView(e->header), overlapping, frames, first, count);
    ASSERT_TRUE(part.ok()) << part.error().message;
    EXPECT_EQ(part->frame_time_s, file().clip.frame_time_s);
    expect_same_frames(*full, first, *part, count);
    // Extra blocks are ignored.
    Result<motion::Clip> with_all =
        codec.decode(file().skeleton, ByteView(e->header), all, frames, first, count);
    ASSERT_TRUE(with_all.ok());
    expect_same_frames(*full, first, *with_all, count);
  }
}

TEST_F(ReferenceOn0201, MissingDuplicateAndMisplacedBlocksAreCorrupt) {
  const ReferenceCodec codec;
  const std::size_t frames = file().clip.frame_count;
  Result<EncodedClip> e = codec.encode(file().skeleton, file().clip, tolerance(0.1));
  ASSERT_TRUE(e.ok());
  std::vector<BlockRef> refs = refs_of(*e);
  const ByteView header(e->header);

  std::vector<BlockRef> missing = {refs[0]};
  Result<motion::Clip> r = codec.decode(file().skeleton, header, missing, frames, 200, 100);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
  EXPECT_EQ(r.error().message, "reference decoder: the block for frames 256.." +
                                   std::to_string(frames) + " is missing");

  std::vector<BlockRef> duplicate = {refs[1], refs[1]};
  r = codec.decode(file().skeleton, header, duplicate, frames, 300, 10);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);

  // A block's bytes under another block's frames.
  std::vector<BlockRef> swapped = {refs[0], refs[1]};
  std::swap(swapped[0].payload, swapped[1].payload);
  r = codec.decode(file().skeleton, header, swapped, frames, 0, 300);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(r.error().message.find("reference block at frames 0..256"), std::string::npos)
      << r.error().message;

  std::vector<BlockRef> misaligned = {refs[0]};
  misaligned[0].first_frame = 3;
  r = codec.decode(file().skeleton, header, misaligned, frames, 0, 10);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);

  // Another stream's blocks do not count.
  std::vector<BlockRef> other_stream = {refs[0]};
  other_stream[0].stream = "residuals";
  r = codec.decode(file().skeleton, header, other_stream, frames, 0, 10);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);

  // The header must describe the clip it is asked about.
  r = codec.decode(file().skeleton, header, refs, frames + 1, 0, 10);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
  r = codec.decode(small_skeleton(), header, refs, frames, 0, 10);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
}

TEST_F(ReferenceOn0201, RangesOutsideTheClipAreUsageErrors) {
  const ReferenceCodec codec;
  const std::size_t frames = file().clip.frame_count;
  Result<EncodedClip> e = codec.encode(file().skeleton, file().clip, tolerance(1.0));
  ASSERT_TRUE(e.ok());
  const std::vector<BlockRef> refs = refs_of(*e);
  for (auto [first, count] : {std::pair<std::size_t, std::size_t>{frames, 1},
                              {frames - 1, 2},
                              {frames + 1, 0},
                              {1, SIZE_MAX}}) {
    Result<motion::Clip> r =
        codec.decode(file().skeleton, ByteView(e->header), refs, frames, first, count);
    ASSERT_FALSE(r.ok()) << first << "+" << count;
    EXPECT_EQ(r.error().code, ErrorCode::kUsage);
    EXPECT_EQ(r.error().message, "reference decoder: " + std::to_string(count) +
                                     " frames from frame " + std::to_string(first) +
                                     " are outside the clip's " + std::to_string(frames) +
                                     " frames");
  }
}

// Figures for the report: stored size per block coding, block size, and decode speed.
TEST_F(ReferenceOn0201, PrintsLayoutFigures) {
  const std::size_t frames = file().clip.frame_count;
  const char* names[] = {"row-major, delta", "channel-major, delta", "row-major, linear",
                         "channel-major, linear"};
  std::size_t best_forced = SIZE_MAX, chosen = 0;
  for (int coding = -1; coding <= 3; ++coding) {
    ReferenceOptions options;
    if (coding >= 0) options.forced_block_coding = static_cast<std::uint8_t>(coding);
    const ReferenceCodec codec(options);
    Result<EncodedClip> e = codec.encode(file().skeleton, file().clip, tolerance(0.01));
    ASSERT_TRUE(e.ok()) << e.error().message;
    std::printf("[ figures  ] 02_01 T=0.01 blocks %-22s %zu B\n",
                coding < 0 ? "per-block best:" : (std::string(names[coding]) + ":").c_str(),
                block_bytes(*e));
    if (coding < 0)
      chosen = block_bytes(*e);
    else
      best_forced = std::min(best_forced, block_bytes(*e));
  }
  EXPECT_LE(chosen, best_forced);
  for (auto [block_frames, level] : {std::pair<std::uint32_t, int>{64, 19},
                                     {128, 19},
                                     {256, 19},
                                     {512, 19},
                                     {1024, 19},
                                     {256, 3},
                                     {256, 9},
                                     {256, 15},
                                     {256, 22}}) {
    ReferenceOptions options;
    options.block_frames = block_frames;
    options.zstd_level = level;
    const ReferenceCodec codec(options);
    const auto start = std::chrono::steady_clock::now();
    Result<EncodedClip> e = codec.encode(file().skeleton, file().clip, tolerance(0.01));
    const double encode_us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
    ASSERT_TRUE(e.ok());
    const std::vector<BlockRef> refs = refs_of(*e);
    const int repeats = 20;
    const auto decode_start = std::chrono::steady_clock::now();
    for (int i = 0; i < repeats; ++i) {
      Result<motion::Clip> d =
          codec.decode(file().skeleton, ByteView(e->header), refs, frames, 0, frames);
      ASSERT_TRUE(d.ok());
    }
    const double decode_us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - decode_start)
            .count() /
        repeats;
    std::printf(
        "[ figures  ] 02_01 T=0.01 block %4u frames, zstd %2d: stored %zu B, encode %.1f "
        "us/frame, decode %.2f us/frame\n",
        block_frames, level, stored_bytes(*e), encode_us / frames, decode_us / frames);
  }
}

// Every sample file the BVH reader accepts, at a tolerance and at a distortion target.
TEST(ReferenceCodec, MeetsTargetsOnEverySampleFile) {
  const ReferenceCodec codec;
  int files = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(test::data_dir())) {
    if (entry.path().extension() != ".bvh") continue;
    Result<io::MotionFile> file = io::read_bvh_file(entry.path().string());
    if (!file.ok()) continue;  // the reader's own tests cover what it refuses
    ++files;
    const io::MotionFile& m = *file;
    for (ErrorTarget target : {tolerance(0.1), distortion(5)}) {
      SCOPED_TRACE(entry.path().filename().string() + " " + target.describe());
      Result<EncodedClip> e = codec.encode(m.skeleton, m.clip, target);
      ASSERT_TRUE(e.ok()) << e.error().message;
      Result<motion::Clip> d = decode_all(codec, m.skeleton, *e, m.clip.frame_count);
      ASSERT_TRUE(d.ok()) << d.error().message;
      const motion::ErrorStats stats = motion::measure_error(m.skeleton, m.clip, *d);
      EXPECT_EQ(stats.max_err, e->achieved.max_err);
      const Sizes sizes = sizes_of(m.skeleton, m.clip);
      if (target.kind == ErrorTargetKind::kTolerance) {
        EXPECT_LE(stats.max_err, 0.1);
      } else if (sizes.spread_rms > 1e-9 * std::max(sizes.pose_rms, 1.0)) {
        EXPECT_LE(stats.d, 5.0);
      } else {
        // A still clip: d is undefined (its denominator is rounding noise).
        EXPECT_LE(stats.max_err, 0.05 * std::max(sizes.pose_rms, 1.0));
      }
      const double raw = 4.0 * m.source_channel_count * m.clip.frame_count;
      std::printf("[ figures  ] %s %s: %zu frames, ratio 1:%.1f, max_err %.3g, d %.3g\n",
                  entry.path().filename().string().c_str(), target.describe().c_str(),
                  m.clip.frame_count, raw / stored_bytes(*e), stats.max_err, stats.d);
    }
  }
  EXPECT_GE(files, 4);
}

TEST(ReferenceCodec, SyntheticClipsMeetTheTolerance) {
  const motion::Skeleton s = small_skeleton();
  const ReferenceCodec codec;
  for (std::size_t frames : {2u, 100u, 600u}) {
    const motion::Clip clip = synthetic_clip(s, frames);
    for (double t : {0.01, 0.1, 1.0}) {
      Result<EncodedClip> e = codec.encode(s, clip, tolerance(t));
      ASSERT_TRUE(e.ok()) << e.error().message;
      Result<motion::Clip> d = decode_all(codec, s, *e, frames);
      ASSERT_TRUE(d.ok()) << d.error().message;
      EXPECT_LE(motion::measure_error(s, clip, *d).max_err, t) << frames << " frames, T " << t;
      EXPECT_LE(e->achieved.max_err, t);
    }
  }
}

TEST(ReferenceCodec, EmptyAndOneFrameClips) {
  const motion::Skeleton s = small_skeleton();
  const ReferenceCodec codec;
  const motion::Clip empty = synthetic_clip(s, 0);
  for (ErrorTarget target : {tolerance(0.01), distortion(5)}) {
    Result<EncodedClip> e = codec.encode(s, empty, target);
    ASSERT_TRUE(e.ok()) << e.error().message;
    EXPECT_TRUE(e->blocks.empty());
    Result<motion::Clip> d = codec.decode(s, ByteView(e->header), {}, 0, 0, 0);
    ASSERT_TRUE(d.ok()) << d.error().message;
    EXPECT_EQ(d->frame_count, 0u);
    EXPECT_EQ(d->joint_count, s.joint_count());
  }

  const motion::Clip one = synthetic_clip(s, 1);
  for (ErrorTarget target : {tolerance(0.01), distortion(5)}) {
    Result<EncodedClip> e = codec.encode(s, one, target);
    ASSERT_TRUE(e.ok()) << e.error().message;
    ASSERT_EQ(e->blocks.size(), 1u);
    EXPECT_EQ(e->blocks[0].frame_count, 1u);
    Result<motion::Clip> d = decode_all(codec, s, *e, 1);
    ASSERT_TRUE(d.ok()) << d.error().message;
    const motion::ErrorStats stats = motion::measure_error(s, one, *d);
    EXPECT_EQ(stats.max_err, e->achieved.max_err);
    if (target.kind == ErrorTargetKind::kTolerance) {
      EXPECT_LE(stats.max_err, 0.01);
    } else {
      // One frame has no spread, so d is undefined: D percent of the pose's RMS size (distance
      // of the points from their centroid) is met as a tolerance instead.
      EXPECT_LE(stats.max_err, 0.05 * sizes_of(s, one).pose_rms);
      EXPECT_GT(stats.max_err, 0.0);
    }
  }
}

TEST(ReferenceCodec, ConstantChannelsAreStoredOnceInTheHeader) {
  const motion::Skeleton s = small_skeleton();
  const ReferenceCodec codec;
  const std::size_t frames = 600;
  // Without Euler anchors, which the moving clip's turns would add to its header.
  motion::Clip moving = synthetic_clip(s, frames);
  moving.euler_anchors.clear();
  std::vector<int> still;
  for (int c = 3; c < s.channel_count(); c += 2) still.push_back(c);
  const motion::Clip half_still = synthetic_clip(s, frames, still);
  Result<EncodedClip> a = codec.encode(s, moving, tolerance(0.05));
  Result<EncodedClip> b = codec.encode(s, half_still, tolerance(0.05));
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_LT(block_bytes(*b), block_bytes(*a) * 3 / 4);

  // Everything still: the blocks hold no residuals at all.
  std::vector<int> all(s.channel_count());
  for (int c = 0; c < s.channel_count(); ++c) all[c] = c;
  motion::Clip still_clip = synthetic_clip(s, frames, all);
  still_clip.euler_anchors.clear();
  Result<EncodedClip> e = codec.encode(s, still_clip, tolerance(0.01));
  ASSERT_TRUE(e.ok()) << e.error().message;
  ASSERT_EQ(e->blocks.size(), 3u);
  for (const EncodedBlock& block : e->blocks) EXPECT_LE(block.payload.size(), kBlobHeaderBytes + 6);
  EXPECT_LT(stored_bytes(*e), 300u);
  EXPECT_GT(e->header.size(), a->header.size());  // the header grows by the constants
  Result<motion::Clip> d = decode_all(codec, s, *e, frames);
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_LE(motion::measure_error(s, still_clip, *d).max_err, 0.01);
  // A still clip has no spread either: a distortion target still encodes.
  Result<EncodedClip> by_d = codec.encode(s, still_clip, distortion(5));
  ASSERT_TRUE(by_d.ok()) << by_d.error().message;
}

TEST(ReferenceCodec, ZeroLengthSkeleton) {
  motion::Skeleton s = small_skeleton();
  for (motion::Joint& j : s.joints) {
    j.offset.setZero();
    if (j.end_site) j.end_site->setZero();
  }
  const ReferenceCodec codec;
  const motion::Clip clip = synthetic_clip(s, 300);
  for (ErrorTarget target : {tolerance(0.01), distortion(1)}) {
    Result<EncodedClip> e = codec.encode(s, clip, target);
    ASSERT_TRUE(e.ok()) << e.error().message;
    Result<motion::Clip> d = decode_all(codec, s, *e, 300);
    ASSERT_TRUE(d.ok()) << d.error().message;
    const motion::ErrorStats stats = motion::measure_error(s, clip, *d);
    if (target.kind == ErrorTargetKind::kTolerance) {
      EXPECT_LE(stats.max_err, 0.01);
    } else {
      EXPECT_LE(stats.d, 1.0);
    }
  }
}

TEST(ReferenceCodec, RefusesBadTargetsAndMismatchedClips) {
  const motion::Skeleton s = small_skeleton();
  const ReferenceCodec codec;
  const motion::Clip clip = synthetic_clip(s, 10);
  Result<EncodedClip> bad = codec.encode(s, clip, tolerance(0));
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code, ErrorCode::kUsage);
  motion::Clip wrong = clip;
  wrong.rotations.pop_back();
  Result<EncodedClip> mismatched = codec.encode(s, wrong, tolerance(0.1));
  ASSERT_FALSE(mismatched.ok());
  EXPECT_EQ(mismatched.error().code, ErrorCode::kInvalidInput);
  motion::Clip not_finite = clip;
  not_finite.translations[3].x() = std::nan("");
  Result<EncodedClip> nan = codec.encode(s, not_finite, tolerance(0.1));
  ASSERT_FALSE(nan.ok());
  EXPECT_EQ(nan.error().code, ErrorCode::kInvalidInput);
  EXPECT_EQ(nan.error().message,
            "reference encoder: frame 3, channel root.Xposition is not finite");
  // A tolerance no quantizer step can meet for these values.
  Result<EncodedClip> tiny = codec.encode(s, clip, tolerance(1e-300));
  ASSERT_FALSE(tiny.ok());
  EXPECT_EQ(tiny.error().code, ErrorCode::kToleranceMissed);
  EXPECT_EQ(tiny.error().message,
            "reference encoder: cannot meet tolerance 1e-300: channel root.Xposition would need a "
            "step too fine for its values");
}

// Every flipped byte and every truncation of a small clip's header and blocks is caught.
TEST(ReferenceCodec, CorruptBytesAreCorruptErrors) {
  const motion::Skeleton s = small_skeleton();
  const ReferenceCodec codec(small_blocks());
  const std::size_t frames = 20;
  const motion::Clip clip = synthetic_clip(s, frames);
  Result<EncodedClip> e = codec.encode(s, clip, tolerance(0.1));
  ASSERT_TRUE(e.ok()) << e.error().message;
  ASSERT_EQ(e->blocks.size(), 3u);
  const std::vector<BlockRef> refs = refs_of(*e);
  auto expect_corrupt = [&](ByteView header, std::span<const BlockRef> blocks,
                            const std::string& trace) {
    Result<motion::Clip> r = codec.decode(s, header, blocks, frames, 0, frames);
    ASSERT_FALSE(r.ok()) << trace;
    EXPECT_EQ(r.error().code, ErrorCode::kCorrupt) << trace;
    EXPECT_FALSE(r.error().message.empty());
  };
  for (std::size_t i = 0; i < e->header.size(); ++i) {
    Bytes bad = e->header;
    bad[i] ^= 0x10;
    expect_corrupt(ByteView(bad), refs, "header byte " + std::to_string(i));
  }
  for (std::size_t n = 0; n < e->header.size(); ++n) {
    expect_corrupt(ByteView(e->header.data(), n), refs, "header cut to " + std::to_string(n));
  }
  for (std::size_t b = 0; b < refs.size(); ++b) {
    const Bytes& payload = e->blocks[b].payload;
    for (std::size_t i = 0; i < payload.size(); ++i) {
      Bytes bad = payload;
      bad[i] ^= 0x01;
      std::vector<BlockRef> blocks = refs;
      blocks[b].payload = ByteView(bad);
      expect_corrupt(ByteView(e->header), blocks,
                     "block " + std::to_string(b) + " byte " + std::to_string(i));
    }
    for (std::size_t n = 0; n < payload.size(); ++n) {
      std::vector<BlockRef> blocks = refs;
      blocks[b].payload = ByteView(payload.data(), n);
      expect_corrupt(ByteView(e->header), blocks,
                     "block " + std::to_string(b) + " cut to " + std::to_string(n));
    }
  }
}

// Hostile payloads behind valid framing (a correct checksum over bad structure): the parsers
// must return kCorrupt or a clip, never crash or allocate hugely.
TEST(ReferenceCodec, HostilePayloadsBehindValidFraming) {
  const motion::Skeleton s = small_skeleton();
  const ReferenceCodec codec(small_blocks());
  const std::size_t frames = 20;
  Result<EncodedClip> e = codec.encode(s, synthetic_clip(s, frames), tolerance(0.1));
  ASSERT_TRUE(e.ok());
  const std::vector<BlockRef> refs = refs_of(*e);
  auto payload_of = [](const Bytes& blob) {
    return Bytes(blob.begin() + kBlobHeaderBytes, blob.end());
  };
  int corrupt = 0, decoded = 0;
  auto check = [&](ByteView header, std::span<const BlockRef> blocks) {
    Result<motion::Clip> r = codec.decode(s, header, blocks, frames, 0, frames);
    if (r.ok()) {
      EXPECT_EQ(r->frame_count, frames);
      ++decoded;
    } else {
      EXPECT_EQ(r.error().code, ErrorCode::kCorrupt) << r.error().message;
      ++corrupt;
    }
  };
  const Bytes header_payload = payload_of(e->header);
  for (std::size_t i = 0; i < header_payload.size(); ++i) {
    for (std::uint8_t mask : {0x01, 0x40, 0xff}) {
      Bytes bad = header_payload;
      bad[i] ^= mask;
      check(ByteView(frame_blob(BlobKind::kReferenceHeader, kReferenceHeaderVersion, bad)), refs);
    }
  }
  for (std::size_t n = 0; n < header_payload.size(); ++n) {
    check(ByteView(frame_blob(BlobKind::kReferenceHeader, kReferenceHeaderVersion,
                              ByteView(header_payload.data(), n))),
          refs);
  }
  for (std::size_t b = 0; b < refs.size(); ++b) {
    const Bytes block_payload = payload_of(e->blocks[b].payload);
    for (std::size_t i = 0; i < block_payload.size(); ++i) {
      for (std::uint8_t mask : {0x01, 0x40, 0xff}) {
        Bytes bad = block_payload;
        bad[i] ^= mask;
        const Bytes blob = frame_blob(BlobKind::kReferenceBlock, 1, bad);
        std::vector<BlockRef> blocks = refs;
        blocks[b].payload = ByteView(blob);
        check(ByteView(e->header), blocks);
      }
    }
  }
  // Random garbage of every small length.
  std::mt19937 rng(5);
  for (int n = 0; n < 200; ++n) {
    Bytes garbage(n % 64);
    for (std::uint8_t& byte : garbage) byte = static_cast<std::uint8_t>(rng());
    check(ByteView(frame_blob(BlobKind::kReferenceHeader, kReferenceHeaderVersion, garbage)), refs);
    std::vector<BlockRef> blocks = refs;
    const Bytes blob = frame_blob(BlobKind::kReferenceBlock, 1, garbage);
    blocks[1].payload = ByteView(blob);
    check(ByteView(e->header), blocks);
  }
  EXPECT_GT(corrupt, 0);
  std::printf("[ figures  ] hostile payloads: %d corrupt, %d decoded to some clip\n", corrupt,
              decoded);
}

TEST(ReferenceCodec, BadOptionsAreRefusedByName) {
  EXPECT_TRUE(ReferenceOptions{}.validate().ok());
  ReferenceOptions zero_blocks;
  zero_blocks.block_frames = 0;
  ReferenceOptions level;
  level.zstd_level = 40;
  ReferenceOptions coding;
  coding.forced_block_coding = 4;
  for (const auto& [options, what] :
       {std::pair{zero_blocks, "block size 0"}, std::pair{level, "zstd level 40"},
        std::pair{coding, "block coding 4"}}) {
    const Status valid = options.validate();
    ASSERT_FALSE(valid.ok()) << what;
    EXPECT_EQ(valid.error().code, ErrorCode::kUsage);
    EXPECT_NE(valid.error().message.find(what), std::string::npos) << valid.error().message;
    const motion::Skeleton s = small_skeleton();
    EXPECT_FALSE(ReferenceCodec(options).encode(s, synthetic_clip(s, 10), tolerance(0.05)).ok());
  }
}

TEST(ReferenceCodec, HostileHeaderCountsAreCapped) {
  const motion::Skeleton s = small_skeleton();
  const ReferenceCodec codec;
  // A raw body claiming a huge block size and a channel count far beyond the skeleton's.
  ByteWriter body;
  body.varint(0);  // no Euler anchors
  body.u8(0);
  body.varint(256);
  body.varint(10);
  body.f64(1.0 / 120);
  body.varint(std::uint64_t{1} << 60);
  const Bytes header =
      frame_blob(BlobKind::kReferenceHeader, kReferenceHeaderVersion, ByteView(body.buffer()));
  Result<motion::Clip> r = codec.decode(s, ByteView(header), {}, 10, 0, 10);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
  EXPECT_EQ(r.error().message,
            "reference header: holds 1152921504606846976 channels, the "
            "skeleton has " +
                std::to_string(s.channel_count()));
  ByteWriter zero_block;
  zero_block.varint(0);
  zero_block.u8(0);
  zero_block.varint(0);
  zero_block.varint(10);
  zero_block.f64(1.0 / 120);
  zero_block.varint(s.channel_count());
  const Bytes zero = frame_blob(BlobKind::kReferenceHeader, kReferenceHeaderVersion,
                                ByteView(zero_block.buffer()));
  r = codec.decode(s, ByteView(zero), {}, 10, 0, 10);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("block size 0 frames"), std::string::npos) << r.error().message;
}

TEST(ReferenceCodec, IsMadeByName) {
  std::unique_ptr<Codec> codec = make_codec("reference");
  ASSERT_NE(codec, nullptr);
  EXPECT_EQ(codec->name(), "reference");
  EXPECT_EQ(make_codec("no-such-codec"), nullptr);
}

}  // namespace
}  // namespace mocarc::codec
