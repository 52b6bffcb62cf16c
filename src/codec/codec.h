// The codec interface: an encoder turns a clip into a header and independently decodable blocks
// of frames; a decoder turns a header and the blocks overlapping a range back into frames.
// Codecs are pure: no I/O, no global state.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "codec/error_target.h"
#include "core/bytes.h"
#include "core/error.h"
#include "motion/clip.h"
#include "motion/metrics.h"
#include "motion/skeleton.h"

namespace mocarc::codec {

struct EncodedBlock {
  std::string stream;  // stream kind, for storage accounting ("frames", "root", "residuals", ...)
  std::uint32_t first_frame = 0;
  std::uint32_t frame_count = 0;
  Bytes payload;  // a framed blob (codec/blob.h)
};

struct EncodedClip {
  std::string codec;    // the codec's name
  std::string variant;  // what the encoder chose, for reports ("coefficients k=3"); may be empty
  Bytes header;         // a framed blob: whatever the whole clip shares
  std::vector<EncodedBlock> blocks;  // ascending first_frame, covering every frame once per stream
  motion::ErrorStats achieved;       // measured against the source by the encoder's own decode
};

struct BlockRef {
  std::string_view stream;
  std::uint32_t first_frame = 0;
  std::uint32_t frame_count = 0;
  ByteView payload;
};

class Codec {
 public:
  virtual ~Codec() = default;
  virtual std::string_view name() const = 0;

  virtual Result<EncodedClip> encode(const motion::Skeleton& skeleton, const motion::Clip& clip,
                                     const ErrorTarget& target) const = 0;

  // Frames [first, first + count) of a clip of `total_frames`, from its header and at least the
  // blocks that overlap the range (others are ignored). Corrupt input gives kCorrupt.
  virtual Result<motion::Clip> decode(const motion::Skeleton& skeleton, ByteView header,
                                      std::span<const BlockRef> blocks, std::size_t total_frames,
                                      std::size_t first, std::size_t count) const = 0;
};

// "reference" (and "pga" once it exists); nullptr for an unknown name.
std::unique_ptr<Codec> make_codec(std::string_view name);

}  // namespace mocarc::codec
