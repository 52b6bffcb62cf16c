// Ranges agree with the whole clip: any range of a stored clip decodes, in every export format,
// to the same numbers as those frames of the whole clip's decode, and a decoded rotation channel
// jumps by more than 90 degrees only where the source's does (docs/codec.md, "Euler anchors").
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "codec/codec.h"
#include "io/asf_amc_reader.h"
#include "io/bvh_reader.h"
#include "motion/kinematics.h"
#include "motion/pose_channels.h"
#include "service/export.h"
#include "support/test_support.h"

namespace mocarc::service {
namespace {

namespace fs = std::filesystem;

struct Source {
  std::string name;
  io::MotionFile file;
  std::vector<double> rows;  // the source's own channel values (BVH); empty for ASF/AMC
};

// The MOTION rows of a BVH text as written, for comparing jumps with the source's.
std::vector<double> bvh_rows(const std::string& text) {
  const std::size_t time = text.find("Frame Time:");
  std::vector<double> rows;
  if (time == std::string::npos) return rows;
  const char* p = text.c_str() + text.find('\n', time);
  for (;;) {
    char* end = nullptr;
    const double v = std::strtod(p, &end);
    if (end == p) break;
    rows.push_back(v);
    p = end;
  }
  return rows;
}

std::vector<Source> sources() {
  std::vector<Source> out;
  std::set<fs::path> files;
  for (const fs::path& dir : {test::data_dir(), test::data_dir() / "fixtures"}) {
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (entry.path().extension() == ".bvh") files.insert(entry.path());
    }
  }
  for (const fs::path& path : files) {
    auto file = io::read_bvh_file(path.string());
    EXPECT_TRUE(file.ok()) << path;
    if (!file) continue;
    out.push_back({path.filename().string(), std::move(*file), bvh_rows(test::read_text(path))});
  }
  const fs::path fixtures = test::data_dir() / "fixtures";
  auto amc = io::read_asf_amc_files((fixtures / "hdm05_dg.asf").string(),
                                    (fixtures / "hdm05_dg_06-03_03_120.amc").string());
  EXPECT_TRUE(amc.ok());
  if (amc) out.push_back({"hdm05_dg_06-03_03_120.amc", std::move(*amc), {}});
  return out;
}

// A tolerance of about 1% of the skeleton's height in its first frame, whatever its units.
double one_percent_of_height(const io::MotionFile& m) {
  const motion::ForwardKinematics fk(m.skeleton);
  std::vector<Eigen::Vector3d> points(fk.point_count());
  fk.positions(m.clip, 0, points.data());
  double low = 1e300, high = -1e300;
  for (const Eigen::Vector3d& p : points) {
    low = std::min(low, p.y());
    high = std::max(high, p.y());
  }
  return high > low ? 0.01 * (high - low) : 0.01;
}

std::string exported(ExportFormat format, const motion::Skeleton& s, const motion::Clip& clip,
                     std::int64_t first) {
  std::ostringstream out;
  write_export(out, format, s, clip, first);
  return out.str();
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// Frames [first, first + count), decoded from the blocks that overlap them only.
motion::Clip decode_range(const codec::Codec& c, const io::MotionFile& m,
                          const codec::EncodedClip& e, std::size_t first, std::size_t count) {
  std::vector<codec::BlockRef> overlapping;
  for (const codec::BlockRef& b : codec::block_refs(e)) {
    if (b.first_frame < first + count && first < b.first_frame + b.frame_count)
      overlapping.push_back(b);
  }
  auto decoded = c.decode(m.skeleton, e.header, codec::model_refs(e), overlapping,
                          m.clip.frame_count, first, count);
  EXPECT_TRUE(decoded.ok()) << decoded.error().message;
  return decoded.ok() ? std::move(*decoded) : motion::Clip{};
}

// Range starts to try: every block boundary, one frame before and after it, and random frames.
std::vector<std::size_t> range_starts(const codec::EncodedClip& e, std::size_t frames,
                                      std::mt19937& rng) {
  std::set<std::size_t> starts = {0};
  for (const codec::EncodedBlock& b : e.blocks) {
    const std::size_t boundary = b.first_frame;
    for (std::size_t f : {boundary - 1, boundary, boundary + 1}) {
      if (f < frames) starts.insert(f);
    }
  }
  for (int i = 0; i < 8; ++i) starts.insert(rng() % frames);
  return {starts.begin(), starts.end()};
}

void expect_ranges_agree(const std::string& codec_name) {
  const auto c = codec::make_codec(codec_name);
  std::mt19937 rng(11);
  for (const Source& source : sources()) {
    SCOPED_TRACE(source.name + ", " + codec_name);
    const io::MotionFile& m = source.file;
    const std::size_t frames = m.clip.frame_count;
    if (frames == 0) continue;
    auto e = c->encode(m.skeleton, m.clip,
                       {codec::ErrorTargetKind::kTolerance, one_percent_of_height(m)});
    ASSERT_TRUE(e.ok()) << e.error().message;
    const motion::Clip whole = decode_range(*c, m, *e, 0, frames);
    const motion::PoseChannels channels(m.skeleton);
    const std::vector<double> whole_rows = channels.all_rows(whole);
    const std::vector<std::string> whole_csv =
        lines(exported(ExportFormat::kCsv, m.skeleton, whole, 0));
    const std::vector<std::string> whole_bvh =
        lines(exported(ExportFormat::kBvh, m.skeleton, whole, 0));
    const std::size_t n = static_cast<std::size_t>(channels.channel_count());
    const std::size_t motion_line = whole_bvh.size() - frames;  // BVH rows end the file
    for (std::size_t first : range_starts(*e, frames, rng)) {
      const std::size_t count = 1 + rng() % std::min<std::size_t>(frames - first, 80);
      SCOPED_TRACE("frames " + std::to_string(first) + " + " + std::to_string(count));
      const motion::Clip range = decode_range(*c, m, *e, first, count);
      ASSERT_EQ(range.frame_count, count);
      const std::vector<double> rows = channels.all_rows(range);
      for (std::size_t i = 0; i < rows.size(); ++i)
        ASSERT_EQ(rows[i], whole_rows[first * n + i]) << "channel " << i % n;
      const std::vector<std::string> csv =
          lines(exported(ExportFormat::kCsv, m.skeleton, range, static_cast<std::int64_t>(first)));
      ASSERT_EQ(csv.size(), count + 1);
      for (std::size_t f = 0; f < count; ++f) ASSERT_EQ(csv[f + 1], whole_csv[first + f + 1]);
      const std::vector<std::string> bvh =
          lines(exported(ExportFormat::kBvh, m.skeleton, range, static_cast<std::int64_t>(first)));
      for (std::size_t f = 0; f < count; ++f)
        ASSERT_EQ(bvh[bvh.size() - count + f], whole_bvh[motion_line + first + f]);
      // JSON and npy are written from the same rows (all_rows), checked above.
    }

    // Jumps: where the decoded channel turns by more than 90 degrees from one frame to the
    // next, the source's does too.
    const std::vector<double>& source_rows =
        source.rows.empty() ? channels.all_rows(m.clip) : source.rows;
    ASSERT_EQ(source_rows.size(), frames * n);
    std::vector<bool> is_rotation;
    for (const motion::Joint& j : m.skeleton.joints) {
      for (motion::ChannelType t : j.channels) is_rotation.push_back(motion::is_rotation(t));
    }
    for (std::size_t f = 1; f < frames; ++f) {
      for (std::size_t k = 0; k < n; ++k) {
        if (!is_rotation[k]) continue;
        const double decoded_step = std::abs(whole_rows[f * n + k] - whole_rows[(f - 1) * n + k]);
        const double source_step = std::abs(source_rows[f * n + k] - source_rows[(f - 1) * n + k]);
        if (decoded_step > 90.0) {
          EXPECT_GT(source_step, 90.0) << "frame " << f << ", channel " << k;
        }
      }
    }
  }
}

TEST(RangeAgreement, PgaRangesDecodeToTheWholeClipsNumbersAndJumpOnlyWithTheSource) {
  expect_ranges_agree("pga");
}

TEST(RangeAgreement, ReferenceRangesDecodeToTheWholeClipsNumbersAndJumpOnlyWithTheSource) {
  expect_ranges_agree("reference");
}

// The anchors a clip's frames need travel with them when a clip is cut and joined again, as the
// server joins decoded tiles.
TEST(RangeAgreement, SlicesJoinedAgainConvertAsTheWhole) {
  const io::MotionFile m = test::load_data_bvh("05_01.bvh");
  const motion::PoseChannels channels(m.skeleton);
  const std::size_t n = static_cast<std::size_t>(channels.channel_count());
  // The clip's rows with every rotation channel turning 4 degrees a frame: anchors all along.
  std::vector<double> spinning = channels.all_rows(m.clip);
  std::size_t k = 0;
  for (const motion::Joint& j : m.skeleton.joints) {
    for (motion::ChannelType t : j.channels) {
      if (motion::is_rotation(t)) {
        for (std::size_t f = 0; f < m.clip.frame_count; ++f) spinning[f * n + k] += 4.0 * f;
      }
      ++k;
    }
  }
  const motion::Clip clip =
      motion::clip_from_rows(m.skeleton, m.clip.frame_time_s, spinning, m.clip.frame_count);
  ASSERT_GT(clip.euler_anchors.size(), m.clip.frame_count / 10);
  const std::vector<double> whole = channels.all_rows(clip);
  for (std::size_t i = 0; i < whole.size(); ++i) ASSERT_NEAR(whole[i], spinning[i], 1e-6) << i;
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const std::size_t first = rng() % (clip.frame_count - 2);
    const std::size_t end = first + 1 + rng() % (clip.frame_count - first - 1);
    const std::size_t cut = first + rng() % (end - first);
    motion::Clip joined = clip.slice(first, cut - first);
    joined.append(clip, cut, end - cut);
    ASSERT_EQ(joined.frame_count, end - first);
    const std::vector<double> rows = channels.all_rows(joined);
    for (std::size_t i = 0; i < rows.size(); ++i) ASSERT_EQ(rows[i], whole[first * n + i]);
  }
}

}  // namespace
}  // namespace mocarc::service
