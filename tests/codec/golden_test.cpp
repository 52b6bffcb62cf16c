// Golden blobs: bytes written by the current format version of each codec must decode to the
// same frames forever. Write the files of a new case with
//   MOCARC_WRITE_GOLDEN=1 build/codec_tests --gtest_filter='*Golden*'
// which writes the cases marked current below; the files already there must come out the same
// (git diff tests/data/golden): a change means the encoder no longer writes the pinned bytes.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

#include "codec/block_sections.h"
#include "codec/codec.h"
#include "codec/pga_codec.h"
#include "core/blob.h"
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
  // Models (the PGA codec's; none for the reference codec).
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
  EXPECT_TRUE(r.varint(count));
  for (std::uint64_t i = 0; i < count; ++i) {
    EncodedModel m;
    EXPECT_TRUE(r.string(m.content_hash, 64) && r.varint(n) && r.bytes(n, view));
    m.payload.assign(view.begin(), view.end());
    u.models.push_back(std::move(m));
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
  for (const motion::EulerAnchor& a : c.euler_anchors) {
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
  const char* suffix = "";  // told apart by their clip and tolerance
  const char* clip = "dataset-1_dash_normal_001.bvh";
  double tolerance = 0.5;
};

constexpr GoldenCase kGoldenCases[] = {
    {"reference", 2, true},
    {"pga", 8, true},
    {"pga", 8, true, "_modelled", "02_01.bvh", 0.177},
    // Tight tolerances, for sections of the other modes (see
    // CurrentPgaGoldensHoldEverySectionMode).
    // 0.01: a tolerance at which one of the clip's short sections codes smallest as varints.
    {"pga", 8, true, "_raw_sections", "dataset-1_dash_normal_001.bvh", 0.01},
    // A joint that turns 20 degrees and back on every frame: one large detail over and over,
    // which zstd's matches take better than the modelled code's raw bits.
    {"pga", 8, true, "_zstd_sections", "fixtures/alternating.bvh", 1e-4},
};

std::string case_name(const GoldenCase& c) {
  return std::string(c.codec) + "_v" + std::to_string(c.version) + c.suffix;
}

class Golden : public ::testing::TestWithParam<GoldenCase> {};

TEST_P(Golden, DecodesToTheRecordedFrames) {
  const std::string codec_name = GetParam().codec;
  const bool write = GetParam().current && std::getenv("MOCARC_WRITE_GOLDEN");
  const auto codec = make_codec(codec_name);
  auto source = io::read_bvh_file(test::data_file(GetParam().clip).string());
  ASSERT_TRUE(source.ok());
  const fs::path blob_file = golden(case_name(GetParam()) + ".bin");
  const fs::path frames_file = golden(case_name(GetParam()) + "_frames.txt");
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
  auto decoded = codec->decode(source->skeleton, u.header, models, refs, source->clip.frame_count,
                               0, source->clip.frame_count);
  ASSERT_TRUE(decoded.ok()) << decoded.error().message;
  if (write) test::write_text(frames_file, frames_text(*decoded));
  EXPECT_EQ(frames_text(*decoded), test::read_text(frames_file));
}

// Together the current PGA goldens pin every mode the block writer chooses among: raw varints
// (0), zstd (1) and context-modelled symbols (2).
TEST(GoldenPga, CurrentPgaGoldensHoldEverySectionMode) {
  // This runs before the cases, which write the files in that mode.
  if (std::getenv("MOCARC_WRITE_GOLDEN")) GTEST_SKIP() << "checked on the next run";
  std::array<int, 4> modes = {0, 0, 0, 0};
  for (const GoldenCase& c : kGoldenCases) {
    if (std::string(c.codec) != "pga" || !c.current) continue;
    const fs::path file = golden(case_name(c) + ".bin");
    ASSERT_TRUE(fs::exists(file)) << file;
    for (const auto& b : unpack(test::read_text(file)).blocks)
      test::count_section_modes(b.payload, modes);
  }
  EXPECT_GT(modes[0], 0) << "no raw section";
  EXPECT_GT(modes[1], 0) << "no zstd section";
  EXPECT_GT(modes[2], 0) << "no modelled section";
  EXPECT_EQ(modes[3], 0);
}

// `blob` framed again, with the same kind and payload, as format `version`.
Bytes restamped(ByteView blob, BlobKind kind, std::uint16_t version) {
  auto opened = open_blob(blob, kind, kPgaFormatVersion, "golden");
  EXPECT_TRUE(opened.ok());
  if (!opened) return {};
  return frame_blob(kind, version, opened->payload);
}

void expect_unreleased(const Error& e, const std::string& what) {
  EXPECT_EQ(e.code, ErrorCode::kCorrupt) << e.message;
  EXPECT_NE(e.message.find(what + ": written by an unreleased mocarc format 7; re-ingest"),
            std::string::npos)
      << e.message;
}

// Only the current format is read: a header or block stamped with an older version (never
// released) is refused by the decoder and by the inspectors, not parsed.
TEST(GoldenPga, HeadersAndBlocksOfAnOlderFormatAreRefused) {
  const auto codec = make_codec("pga");
  auto source = io::read_bvh_file(test::data_file("dataset-1_dash_normal_001.bvh").string());
  ASSERT_TRUE(source.ok());
  const Unpacked u = unpack(test::read_text(golden("pga_v8.bin")));
  ASSERT_FALSE(u.blocks.empty());
  std::vector<BlockRef> refs;
  for (const auto& b : u.blocks)
    refs.push_back({b.stream, b.first_frame, b.frame_count, b.payload});
  std::vector<ModelRef> models;
  for (const auto& m : u.models) models.push_back({m.content_hash, m.payload});
  const std::size_t frames = source->clip.frame_count;
  auto decode = [&](ByteView header, const std::vector<BlockRef>& blocks) {
    return codec->decode(source->skeleton, header, models, blocks, frames, 0, frames);
  };
  ASSERT_TRUE(decode(u.header, refs).ok());

  const Bytes old_header = restamped(u.header, BlobKind::kPgaHeader, 7);
  auto r = decode(old_header, refs);
  ASSERT_FALSE(r.ok());
  expect_unreleased(r.error(), "pga header");
  auto stats = PgaCodec::inspect(old_header);
  ASSERT_FALSE(stats.ok());
  expect_unreleased(stats.error(), "pga header");

  const Bytes old_block = restamped(u.blocks[0].payload, BlobKind::kPgaBlock, 7);
  std::vector<BlockRef> old_refs = refs;
  old_refs[0].payload = old_block;
  r = decode(u.header, old_refs);
  ASSERT_FALSE(r.ok());
  expect_unreleased(r.error(), "pga block at frame 0");
  auto streams = PgaCodec::block_stream_bytes(old_block);
  ASSERT_FALSE(streams.ok());
  expect_unreleased(streams.error(), "pga block");
}

INSTANTIATE_TEST_SUITE_P(Codecs, Golden, ::testing::ValuesIn(kGoldenCases),
                         [](const auto& info) { return case_name(info.param); });

}  // namespace
}  // namespace mocarc::codec
