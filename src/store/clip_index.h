// A clip's block index: where its header and each of its blocks lie in the clip's body blob,
// and its segments. The body is the header followed by the blocks' payloads in index order;
// the index is a small blob beside it, so that a range read fetches the index and then only
// the bytes of the blocks it needs (docs/format.md, "Clip rows"). Written once for both
// backends; pure.
//
// Layout (format 2): u8 version, then unsigned LEB128 varints: header size; of it, the bytes of
// the codec's Euler anchors (reported as a stream of their own); stream count and
// each stream's name (size, bytes); segment count and for each: frame count, model reference
// (0: none, else 1 + an index into the model list), variant (size, bytes); model count and each
// model id; block count and for each: stream index, first frame (as a difference from the
// previous block of the same stream's end), frame count, size. Then an XXH3-64 of all of that,
// little-endian. Offsets are implied: blocks follow the header in index order.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/bytes.h"
#include "core/error.h"

namespace mocarc::store {

inline constexpr std::uint8_t kClipIndexVersion = 2;

struct IndexedSegment {
  std::int64_t first_frame = 0;  // implied by the segments before it
  std::int64_t frame_count = 0;
  std::optional<std::int64_t> model_id;
  std::string variant;
};

struct IndexedBlock {
  std::string stream;
  std::int64_t first_frame = 0;
  std::int64_t frame_count = 0;
  std::int64_t offset = 0;  // in the body; implied by the blocks before it
  std::int64_t size = 0;
};

struct ClipIndex {
  std::int64_t header_size = 0;
  std::int64_t euler_anchor_bytes = 0;   // of the header
  std::vector<IndexedSegment> segments;  // consecutive from frame 0 (or none)
  std::vector<IndexedBlock> blocks;      // by stream, then first frame
  std::int64_t body_size() const;
};

// Blocks must come sorted by stream, then first frame (sort_blocks_for_index does it); offsets
// and first frames of segments are filled in from sizes and counts.
Bytes encode_clip_index(ClipIndex& index);
// Checks version, checksum, structure and that nothing runs past `body_size` (pass -1 when the
// body's size is not known); `where` names the clip in messages.
Result<ClipIndex> decode_clip_index(ByteView bytes, std::int64_t body_size, std::string_view where);

// The blocks overlapping [first, end), as indexes into index.blocks.
std::vector<std::size_t> blocks_overlapping(const ClipIndex& index, std::int64_t first,
                                            std::int64_t end);
// The segment holding `frame` (segments are consecutive from frame 0), or -1.
int segment_of(const ClipIndex& index, std::int64_t frame);

}  // namespace mocarc::store
