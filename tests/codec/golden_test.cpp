// Golden blobs: bytes written by every format version of each codec must decode to the same
// frames forever. Write the files of a new format version (never rewrite an old one) with
//   MOCARC_WRITE_GOLDEN=1 build/codec_tests --gtest_filter='*Golden*'
// which writes only the versions marked current below.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

#include "codec/block_sections.h"
#include "codec/codec.h"
#include "core/bytes.h"
#include "io/bvh_reader.h"
#include "support/test_support.h"

namespace mocarc::codec {
namespace {

namespace fs = std::filesystem;

fs::path golden(const std::string& name) { return test::data_dir() / "golden" / name; }

Bytes pack(const EncodedClip& e) {
  ByteWriter w;
  w.varint(e.header.size());
  w.bytes(e.header);
  w.varint(e.blocks.size());
  for (const auto& b : e.blocks) {
    w.string(b.stream);
    w.varint(b.first_frame);
    w.varint(b.frame_count);
    w.varint(b.payload.size());
    w.bytes(b.payload);
  }
  // Models (format 2 of the PGA codec on); version 1 files end before this.
  w.varint(e.models.size());
  for (const auto& m : e.models) {
    w.string(m.content_hash);
    w.varint(m.payload.size());
    w.bytes(m.payload);
  }
  return w.take();
}

struct Unpacked {
  Bytes header;
  std::vector<EncodedBlock> blocks;
  std::vector<EncodedModel> models;
};

Unpacked unpack(const std::string& text) {
  const ByteView bytes(reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
  ByteReader r(bytes, "golden");
  Unpacked u;
  std::uint64_t n = 0, count = 0;
  ByteView view;
  EXPECT_TRUE(r.varint(n) && r.bytes(n, view));
  u.header.assign(view.begin(), view.end());
  EXPECT_TRUE(r.varint(count));
  for (std::uint64_t i = 0; i < count; ++i) {
    EncodedBlock b;
    std::uint64_t first = 0, frames = 0;
    EXPECT_TRUE(r.string(b.stream, 64) && r.varint(first) && r.varint(frames) && r.varint(n) &&
                r.bytes(n, view));
    b.first_frame = static_cast<std::uint32_t>(first);
    b.frame_count = static_cast<std::uint32_t>(frames);
    b.payload.assign(view.begin(), view.end());
    u.blocks.push_back(std::move(b));
  }
  if (!r.at_end()) {
    EXPECT_TRUE(r.varint(count));
    for (std::uint64_t i = 0; i < count; ++i) {
      EncodedModel m;
      EXPECT_TRUE(r.string(m.content_hash, 64) && r.varint(n) && r.bytes(n, view));
      m.payload.assign(view.begin(), view.end());
      u.models.push_back(std::move(m));
    }
  }
  EXPECT_TRUE(r.at_end());
  return u;
}

std::string frames_text(const motion::Clip& c) {
  std::string out;
  char line[128];
  for (const auto& q : c.rotations) {
    std::snprintf(line, sizeof line, "%.17g %.17g %.17g %.17g\n", q.w(), q.x(), q.y(), q.z());
    out += line;
  }
  for (const auto& t : c.translations) {
    std::snprintf(line, sizeof line, "%.17g %.17g %.17g\n", t.x(), t.y(), t.z());
    out += line;
  }
  for (const motion::EulerAnchor& a : c.euler_anchors) {  // format 7 on
    std::snprintf(line, sizeof line, "anchor %u %u %d %d %d\n", a.frame, a.joint, a.degrees[0],
                  a.degrees[1], a.degrees[2]);
    out += line;
  }
  return out;
}

struct GoldenCase {
  const char* codec;
  int version;
  bool current;             // written by this build (MOCARC_WRITE_GOLDEN)
  const char* suffix = "";  // told apart by what else changed (the pose model format)
  const char* clip = "dataset-1_dash_normal_001.bvh";
  double tolerance = 0.5;
  // Holds context-modelled sections (formats 5 on): the short default clip's stay raw or zstd.
  bool modelled = false;
};

class Golden : public ::testing::TestWithParam<GoldenCase> {};

TEST_P(Golden, DecodesToTheRecordedFrames) {
  const std::string codec_name = GetParam().codec;
  const std::string version = "_v" + std::to_string(GetParam().version) + GetParam().suffix;
  const bool write = GetParam().current && std::getenv("MOCARC_WRITE_GOLDEN");
  const auto codec = make_codec(codec_name);
  auto source = io::read_bvh_file(test::data_file(GetParam().clip).string());
  ASSERT_TRUE(source.ok());
  const fs::path blob_file = golden(codec_name + version + ".bin");
  const fs::path frames_file = golden(codec_name + version + "_frames.txt");
  if (write) {
    auto e = codec->encode(source->skeleton, source->clip,
                           {ErrorTargetKind::kTolerance, GetParam().tolerance});
    ASSERT_TRUE(e.ok());
    const Bytes packed = pack(*e);
    test::write_text(blob_file, std::string(packed.begin(), packed.end()));
  }
  ASSERT_TRUE(fs::exists(blob_file)) << blob_file;
  const Unpacked u = unpack(test::read_text(blob_file));
  std::vector<BlockRef> refs;
  for (const auto& b : u.blocks)
    refs.push_back({b.stream, b.first_frame, b.frame_count, b.payload});
  std::vector<ModelRef> models;
  for (const auto& m : u.models) models.push_back({m.content_hash, m.payload});
  if (GetParam().modelled) {
    std::array<int, 4> modes = {0, 0, 0, 0};
    for (const auto& b : u.blocks) test::count_section_modes(b.payload, modes);
    EXPECT_GT(modes[2], 0) << "no modelled section";
  }
  auto decoded = codec->decode(source->skeleton, u.header, models, refs, source->clip.frame_count,
                               0, source->clip.frame_count);
  ASSERT_TRUE(decoded.ok()) << decoded.error().message;
  if (write) test::write_text(frames_file, frames_text(*decoded));
  EXPECT_EQ(frames_text(*decoded), test::read_text(frames_file));
}

// Format 4 lists only the translation slots that are not the skeleton's offset, and stores only
// the steps of the streams a segment has: the Bandai clip's 21 translation slots, one animated,
// took a byte each in format 3.
TEST(GoldenPga, FormatFourHeadersAreSmallerThanFormatThreesForTheSameClip) {
  const fs::path v3 = golden("pga_v3_models_v2.bin"), v4 = golden("pga_v4.bin");
  ASSERT_TRUE(fs::exists(v3) && fs::exists(v4));
  const Unpacked old_clip = unpack(test::read_text(v3)), new_clip = unpack(test::read_text(v4));
  EXPECT_LE(new_clip.header.size() + 17, old_clip.header.size())
      << new_clip.header.size() << " against " << old_clip.header.size();
}

INSTANTIATE_TEST_SUITE_P(
    Codecs, Golden,
    ::testing::Values(GoldenCase{"reference", 2, true}, GoldenCase{"pga", 1, false},
                      GoldenCase{"pga", 2, false}, GoldenCase{"pga", 3, false},  // pose models v1
                      GoldenCase{"pga", 3, false, "_models_v2"}, GoldenCase{"pga", 4, false},
                      GoldenCase{"pga", 5, false},
                      // Written by the build of 992f1d5.
                      GoldenCase{"pga", 5, false, "_modelled", "02_01.bvh", 0.177, true},
                      GoldenCase{"pga", 6, false},
                      GoldenCase{"pga", 6, false, "_modelled", "02_01.bvh", 0.177, true},
                      GoldenCase{"pga", 7, true},
                      GoldenCase{"pga", 7, true, "_modelled", "02_01.bvh", 0.177, true}),
    [](const auto& info) {
      return std::string(info.param.codec) + "_v" + std::to_string(info.param.version) +
             info.param.suffix;
    });

}  // namespace
}  // namespace mocarc::codec
