// service/range_writer.h: a range written in pieces, on any number of threads, has the bytes of
// write_export over the whole range's decode, in every format; the cuts fall on block starts.
#include "service/range_writer.h"

#include <gtest/gtest.h>

#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "codec/codec.h"
#include "codec/pga_codec.h"
#include "codec/reference_codec.h"
#include "service/decoded_frames.h"
#include "support/test_support.h"

namespace mocarc::service {
namespace {

store::StoredBlock block_at(std::int64_t first, std::int64_t frames) {
  store::StoredBlock b;
  b.stream = "pga";
  b.first_frame = first;
  b.frame_count = frames;
  return b;
}

TEST(RangeCuts, FallOnBlockStartsAndJoinShortPieces) {
  const std::vector<store::StoredBlock> blocks = {block_at(0, 100), block_at(100, 100),
                                                  block_at(200, 300), block_at(500, 50)};
  EXPECT_EQ(range_cuts(blocks, 0, 550, 1), (std::vector<std::int64_t>{0, 100, 200, 500, 550}));
  // Pieces of at least 150 frames: 100 is too near 0, 200 is far enough.
  EXPECT_EQ(range_cuts(blocks, 0, 550, 150), (std::vector<std::int64_t>{0, 200, 500, 550}));
  // A range that starts and ends inside blocks.
  EXPECT_EQ(range_cuts(blocks, 150, 360, 1), (std::vector<std::int64_t>{150, 200, 500, 510}));
  EXPECT_EQ(range_cuts(blocks, 120, 10, 1), (std::vector<std::int64_t>{120, 130}));
  EXPECT_EQ(range_cuts(blocks, 0, 0, 1), (std::vector<std::int64_t>{0}));
}

// "" for equal texts, else where they first differ and the text around it in each.
std::string first_difference(const std::string& a, const std::string& b) {
  std::size_t at = 0;
  while (at < a.size() && at < b.size() && a[at] == b[at]) ++at;
  if (at == a.size() && at == b.size()) return "";
  const std::size_t from = at < 40 ? 0 : at - 40;
  return "at byte " + std::to_string(at) + " of " + std::to_string(a.size()) + " and " +
         std::to_string(b.size()) + ": '" + a.substr(from, 80) + "' against '" +
         b.substr(from, 80) + "'";
}

// The clip encoded by `codec_name` in blocks of at most 128 frames, as the store hands it to
// extract.
store::ClipPayload payload_of(const io::MotionFile& m, const std::string& codec_name,
                              double tolerance) {
  codec::PgaOptions pga;
  pga.max_block_frames = 128;
  codec::ReferenceOptions reference;
  reference.block_frames = 128;
  std::unique_ptr<codec::Codec> c;
  if (codec_name == "pga") {
    c = std::make_unique<codec::PgaCodec>(pga);
  } else {
    c = std::make_unique<codec::ReferenceCodec>(reference);
  }
  auto e = c->encode(m.skeleton, m.clip, {codec::ErrorTargetKind::kTolerance, tolerance});
  EXPECT_TRUE(e.ok()) << e.error().message;
  store::ClipPayload p;
  if (!e) return p;
  p.record.id = 1;
  p.record.codec = codec_name;
  p.record.frames = static_cast<std::int64_t>(m.clip.frame_count);
  p.record.frame_time_s = m.clip.frame_time_s;
  p.skeleton = m.skeleton;
  p.header = e->header;
  for (const codec::EncodedModel& model : e->models) {
    p.models.push_back(
        {0, model.content_hash, model.topology_hash, model.components, model.payload});
  }
  for (const codec::EncodedBlock& b : e->blocks) {
    p.blocks.push_back({b.stream, b.first_frame, b.frame_count, b.payload});
  }
  return p;
}

TEST(WriteRange, EqualsTheWholeRangesExportOnAnyNumberOfThreads) {
  const io::MotionFile m = test::load_data_bvh("05_01.bvh");
  for (const std::string codec_name : {"pga", "reference"}) {
    const store::ClipPayload payload = payload_of(m, codec_name, 0.5);
    ASSERT_GT(payload.blocks.size(), 1u) << codec_name << ": a test of one piece proves nothing";
    const auto frames = static_cast<std::int64_t>(m.clip.frame_count);
    const std::int64_t boundary = payload.blocks[1].first_frame;
    const std::vector<std::pair<std::int64_t, std::int64_t>> ranges = {
        {0, frames}, {boundary - 1, frames - boundary + 1}, {1, boundary}, {boundary, 1}};
    for (const auto& [first, count] : ranges) {
      auto whole = decode_clip_frames(payload, payload.blocks, first, count);
      ASSERT_TRUE(whole.ok()) << whole.error().message;
      for (ExportFormat format :
           {ExportFormat::kBvh, ExportFormat::kCsv, ExportFormat::kJson, ExportFormat::kNpy}) {
        std::ostringstream expected;
        write_export(expected, format, payload.skeleton, *whole, first);
        for (int threads : {0, 1, 2, 3}) {
          std::ostringstream written;
          RangeWriting how;
          how.threads = threads;
          how.min_piece_frames = 1;
          ASSERT_TRUE(write_range(written, format, payload, first, count, how).ok());
          EXPECT_EQ(first_difference(written.str(), expected.str()), "")
              << codec_name << " frames " << first << " + " << count << ", format "
              << static_cast<int>(format) << ", " << threads << " threads";
        }
      }
    }
  }
}

TEST(WriteRange, ABlockThatFailsToDecodeIsAnErrorAndStopsTheWriting) {
  const io::MotionFile m = test::load_data_bvh("05_01.bvh");
  store::ClipPayload payload = payload_of(m, "pga", 0.5);
  ASSERT_GT(payload.blocks.size(), 2u);
  // The last block's magic is damaged: its decode fails, the pieces before it do not.
  store::StoredBlock& last = payload.blocks.back();
  last.payload[2] ^= 0x7f;
  RangeWriting how;
  how.threads = 2;
  how.min_piece_frames = 1;
  std::ostringstream written;
  const Status st = write_range(written, ExportFormat::kCsv, payload, 0,
                                static_cast<std::int64_t>(m.clip.frame_count), how);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::kCorrupt) << st.error().message;
  // Nothing of the failed piece or after it: the text ends before the last block's frames.
  const std::string text = written.str();
  EXPECT_EQ(text.find("\n" + std::to_string(last.first_frame) + ","), std::string::npos);
}

}  // namespace
}  // namespace mocarc::service
