// store/clip_index.h: a clip's block index round-trips, and an index that decodes must stay
// inside the numbers the encoder can write again (two of clip_index_fuzz's finds).
#include "store/clip_index.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/bytes.h"
#include "core/hash.h"

namespace mocarc::store {
namespace {

// An index of one stream "a" and no segments, with these blocks as (gap field, frames, size),
// checksummed as the store writes it.
Bytes raw_index(const std::vector<std::array<std::uint64_t, 3>>& blocks) {
  ByteWriter w;
  w.u8(kClipIndexVersion);
  w.varint(0);  // header size
  w.varint(0);  // Euler anchor bytes
  w.varint(1);
  w.varint(1);
  w.u8('a');
  w.varint(0);  // segments
  w.varint(0);  // models
  w.varint(blocks.size());
  for (const auto& [gap, frames, size] : blocks) {
    w.varint(0);
    w.varint(gap);
    w.varint(frames);
    w.varint(size);
  }
  Bytes out = w.take();
  const std::uint64_t sum = checksum64(out);
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>(sum >> (8 * i)));
  return out;
}

TEST(ClipIndex, RoundTripsAndRefusesNumbersItCouldNotWriteAgain) {
  ClipIndex index;
  index.header_size = 40;
  index.euler_anchor_bytes = 7;
  index.blocks = {{"a", 0, 16, 0, 100}, {"a", 16, 16, 0, 90}, {"b", 0, 32, 0, 50}};
  const Bytes bytes = encode_clip_index(index);
  auto back = decode_clip_index(bytes, index.body_size(), "clip 1");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->header_size, 40);
  EXPECT_EQ(back->euler_anchor_bytes, 7);
  ASSERT_EQ(back->blocks.size(), 3u);
  EXPECT_EQ(back->blocks[1].first_frame, 16);
  EXPECT_EQ(back->blocks[2].offset, 40 + 100 + 90);

  const std::uint64_t quarter = std::numeric_limits<std::int64_t>::max() / 4;
  ASSERT_TRUE(decode_clip_index(raw_index({{0, 1, 10}, {0, 1, 10}}), -1, "clip 2").ok());
  // A block ending so far out that the next gap could not be stored again.
  auto far = decode_clip_index(raw_index({{quarter - 1, quarter, 10}}), -1, "clip 3");
  ASSERT_FALSE(far.ok());
  EXPECT_EQ(far.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(far.error().message.find("ends past frame"), std::string::npos) << far.error().message;
  // Sizes that are each in range but add up past any body.
  auto huge = decode_clip_index(raw_index({{0, 1, quarter}, {0, 1, quarter}}), -1, "clip 4");
  ASSERT_FALSE(huge.ok());
  EXPECT_NE(huge.error().message.find("ends past any body's size"), std::string::npos)
      << huge.error().message;
}

}  // namespace
}  // namespace mocarc::store
