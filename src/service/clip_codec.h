// The service's use of a codec: encode with the guarantee checked (the encoder's output is
// decoded again and measured against the source before anything is stored), and decode a range
// of a stored clip from the blocks the store loaded.
#pragma once

#include <span>

#include "codec/codec.h"
#include "store/archive.h"

namespace mocarc::service {

// Encodes and checks: the full decode must meet `target` against `clip`, or the result is a
// kToleranceMissed error. EncodedClip::achieved holds the measured figures; `decoded`, if given,
// receives the frames the check decoded (the archive's own frames).
Result<codec::EncodedClip> encode_checked(const codec::Codec& codec,
                                          const motion::Skeleton& skeleton,
                                          const motion::Clip& clip,
                                          const codec::ErrorTarget& target,
                                          const codec::EncodeContext& context = {},
                                          motion::Clip* decoded_out = nullptr);

// Frames [first, first + count) of a stored clip, from a payload loaded for that range.
Result<motion::Clip> decode_range(const store::ClipPayload& payload, std::int64_t first,
                                  std::int64_t count);
// The same from a clip's head (a payload loaded for an empty range: record, skeleton, header)
// and the blocks overlapping the range, loaded apart: for callers that keep heads cached.
Result<motion::Clip> decode_range(const store::ClipPayload& head,
                                  std::span<const store::StoredBlock> blocks, std::int64_t first,
                                  std::int64_t count);

// A frame range as `--frames A:B` writes it: 0-based, A inclusive, B exclusive, either side
// empty. Checked against the clip's frame count.
struct FrameRange {
  std::int64_t first = 0;
  std::int64_t count = 0;
};
Result<FrameRange> parse_frame_range(std::string_view text, std::int64_t frames);

}  // namespace mocarc::service
