// The codec interface: an encoder turns a clip into a header and independently decodable blocks
// of frames; a decoder turns a header and the blocks overlapping a range back into frames.
// Codecs are pure: no I/O, and no state that outlives a call and could change its result (the
// one thing kept between calls is each thread's zstd scratch contexts, codec/entropy.cpp).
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

// A pose model the clip refers to (by content hash): new, or reused from the archive. Every
// model a header names travels with the clip, so that its transaction is complete on its own.
struct EncodedModel {
  std::string content_hash;   // content_hash_hex(payload)
  std::string topology_hash;  // codec/pose_model.h topology_hash of the skeleton
  int components = 0;
  bool reused = false;  // offered by EncodeContext (true) or built for this clip (false)
  Bytes payload;        // a framed blob
};

// Frames [first_frame, first_frame + frame_count) coded with one model (or none: model < 0).
struct EncodedSegment {
  std::uint32_t first_frame = 0;
  std::uint32_t frame_count = 0;
  int model = -1;       // index into EncodedClip::models
  std::string variant;  // what the encoder chose for the segment
};

struct EncodedClip {
  std::string codec;    // the codec's name
  std::string variant;  // what the encoder chose, for reports ("k=3 -2 levels"); may be empty
  Bytes header;         // a framed blob: whatever the whole clip shares
  // Of `header`, the clip's Euler anchors (codec/euler_anchor_section.h), which reports count
  // as a stream of their own.
  std::size_t euler_anchor_bytes = 0;
  std::vector<EncodedBlock> blocks;  // ascending first_frame, covering every frame once per stream
  std::vector<EncodedModel> models;
  std::vector<EncodedSegment> segments;  // ascending, covering every frame once
  motion::ErrorStats achieved;           // measured against the source by the encoder's own decode
};

struct BlockRef {
  std::string_view stream;
  std::uint32_t first_frame = 0;
  std::uint32_t frame_count = 0;
  ByteView payload;
};

struct ModelRef {
  std::string_view content_hash;
  ByteView payload;
};

struct SharedPoseModel;

// What an encoder may reuse: pose models already in the archive (or made earlier in this ingest)
// for skeletons of the same topology. Empty: every clip gets models of its own.
struct EncodeContext {
  std::vector<std::shared_ptr<const SharedPoseModel>> shared_models;
};

class Codec {
 public:
  virtual ~Codec() = default;
  virtual std::string_view name() const = 0;

  virtual Result<EncodedClip> encode(const motion::Skeleton& skeleton, const motion::Clip& clip,
                                     const ErrorTarget& target,
                                     const EncodeContext& context) const = 0;
  Result<EncodedClip> encode(const motion::Skeleton& skeleton, const motion::Clip& clip,
                             const ErrorTarget& target) const {
    return encode(skeleton, clip, target, EncodeContext{});
  }

  // Frames [first, first + count) of a clip of `total_frames`, from its header, the models it
  // names and at least the blocks that overlap the range (others are ignored). Corrupt input
  // gives kCorrupt.
  virtual Result<motion::Clip> decode(const motion::Skeleton& skeleton, ByteView header,
                                      std::span<const ModelRef> models,
                                      std::span<const BlockRef> blocks, std::size_t total_frames,
                                      std::size_t first, std::size_t count) const = 0;
  Result<motion::Clip> decode(const motion::Skeleton& skeleton, ByteView header,
                              std::span<const BlockRef> blocks, std::size_t total_frames,
                              std::size_t first, std::size_t count) const {
    return decode(skeleton, header, {}, blocks, total_frames, first, count);
  }
};

// The clip's blocks and models as decode takes them (views into `clip`).
std::vector<BlockRef> block_refs(const EncodedClip& clip);
std::vector<ModelRef> model_refs(const EncodedClip& clip);

// "reference" (and "pga" once it exists); nullptr for an unknown name.
std::unique_ptr<Codec> make_codec(std::string_view name);

}  // namespace mocarc::codec
