// Decoded frames with their channel rows, and a range cut from consecutive pieces of them: how
// `extract` decodes a range, and how the server answers one from the tiles it keeps decoded.
// A frame's rows depend on its rotation and the clip's Euler anchors alone
// (motion/euler_anchor.h), so rows cut from pieces equal those of the whole clip's decode.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "core/error.h"
#include "motion/clip.h"
#include "store/archive.h"

namespace mocarc::service {

struct DecodedFrames {
  motion::Clip clip;
  std::vector<double> rows;  // motion::PoseChannels::all_rows(clip), frames x channels
};

// Frames [first, first + count) of a stored clip, from its head (record, skeleton, header,
// models) and the blocks overlapping them. A decode that gives another number of frames is a
// kCorrupt error.
Result<motion::Clip> decode_clip_frames(const store::ClipPayload& head,
                                        std::span<const store::StoredBlock> blocks,
                                        std::int64_t first, std::int64_t count);

// The same with their rows, as the server keeps them.
Result<DecodedFrames> decode_frames(const store::ClipPayload& head,
                                    std::span<const store::StoredBlock> blocks, std::int64_t first,
                                    std::int64_t count);

// A piece of a clip's decoded frames: where it starts in the clip, and its frames.
struct FramePiece {
  std::int64_t first_frame = 0;
  const DecodedFrames* frames = nullptr;
};

// Frames [first, first + count) cut from pieces that cover them, consecutive and in order.
DecodedFrames cut_range(std::span<const FramePiece> pieces, std::int64_t first, std::int64_t count);

}  // namespace mocarc::service
