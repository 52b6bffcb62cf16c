// Writing a stored clip's frame range as `extract` does. The range is cut where its blocks
// begin; each piece is decoded and formatted on one of a few threads, and the pieces are
// written in order. Memory holds the pieces in flight, not the range, and on two cores
// decoding and formatting run side by side (docs/architecture.md, "Extract"). The bytes are
// those of write_export over the whole range's decode: a frame's rows depend on its rotation
// and the clip's Euler anchors alone (service/decoded_frames.h).
#pragma once

#include <cstdint>
#include <ostream>
#include <span>
#include <vector>

#include "core/error.h"
#include "service/export.h"
#include "store/records.h"

namespace mocarc::service {

struct RangeWriting {
  int threads = 1;  // decoding and formatting, besides the caller's, which writes
  // A piece shorter than this is joined to the next (the range's last piece excepted): each
  // decode reads the clip's header and models again.
  std::int64_t min_piece_frames = 256;
};

// Frames [first, first + count) of the clip in `payload` (its head and at least the blocks
// overlapping the range). A decode error stops the writing at the piece that failed: what was
// written before it stays written, so write to a file that is renamed into place only on
// success (io/output_file.h).
Status write_range(std::ostream& out, ExportFormat format, const store::ClipPayload& payload,
                   std::int64_t first, std::int64_t count, const RangeWriting& how);

// Where write_range cuts [first, first + count): first, each block's first frame inside the
// range whose piece so far has at least `min_frames`, and the range's end.
std::vector<std::int64_t> range_cuts(std::span<const store::StoredBlock> blocks, std::int64_t first,
                                     std::int64_t count, std::int64_t min_frames);

}  // namespace mocarc::service
