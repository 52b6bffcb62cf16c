// The decoder: frames of a range from the header, the models it names and the blocks of the
// range.
#pragma once

#include <cstddef>
#include <span>

#include "codec/codec.h"
#include "core/bytes.h"
#include "core/error.h"
#include "motion/clip.h"
#include "motion/skeleton.h"

namespace mocarc::codec::pga {

// PgaCodec::decode, its range checked.
Result<motion::Clip> decode_clip(const motion::Skeleton& skeleton, ByteView header,
                                 std::span<const ModelRef> models, std::span<const BlockRef> blocks,
                                 std::size_t total_frames, std::size_t first, std::size_t count);

// Frames [from_first, from_first + n) of `from` into `to` at `to_first` (one skeleton's clips).
void copy_frames(const motion::Clip& from, std::size_t from_first, std::size_t n, motion::Clip& to,
                 std::size_t to_first);

}  // namespace mocarc::codec::pga
