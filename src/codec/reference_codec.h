// The reference codec: the simple, honest baseline every other figure is compared with.
//
// Per-channel uniform quantization of the source's channel values (BVH rows: positions in source
// units, angles in degrees), steps derived from the error target and scaled by a rate search that
// measures the decoded error; prediction along time; zigzag varints; zstd. Frames are stored in
// blocks of a fixed number of frames, each decodable alone (stream "frames").
//
// Header blob (BlobKind::kReferenceHeader, format version 2), payload:
//   the clip's Euler anchors (codec/euler_anchor_section.h), u8 coding (0: body follows raw, 1:
//   body is one zstd frame), then the body: varint block_frames, varint frame_count, f64
//   frame_time_s, varint channel_count, per channel: f32 step, u8 kind (0 varying, 1 constant),
//   [svarint quantized value if constant].
// Block blob (BlobKind::kReferenceBlock, format version 1), payload:
//   varint first_frame, varint frame_count, u8 coding (bit 0: 1 = channel-major, 0 = row-major;
//   bit 1: predictor, 0 = previous, 1 = linear), then, when any channel varies, one zstd frame of
//   svarint residuals of the varying channels (value = quantized * step).
#pragma once

#include <cstdint>
#include <optional>

#include "codec/codec.h"

namespace mocarc::codec {

inline constexpr std::uint16_t kReferenceHeaderVersion = 2;
inline constexpr std::uint16_t kReferenceFormatVersion = 1;  // of blocks
inline constexpr std::uint32_t kReferenceBlockFrames = 256;

struct ReferenceOptions {
  std::uint32_t block_frames = kReferenceBlockFrames;
  int zstd_level = 19;
  // Block coding (0..3, see the format above) forced on every block, for measurements; by
  // default each block keeps the smallest.
  std::optional<std::uint8_t> forced_block_coding;

  // kUsage, naming the setting, for one outside what the encoder can do.
  Status validate() const;
};

class ReferenceCodec final : public Codec {
 public:
  ReferenceCodec() = default;
  explicit ReferenceCodec(ReferenceOptions options) : options_(options) {}

  std::string_view name() const override { return "reference"; }

  using Codec::decode;
  using Codec::encode;

  // The reference codec has no models: the context and the model list are not used.
  Result<EncodedClip> encode(const motion::Skeleton& skeleton, const motion::Clip& clip,
                             const ErrorTarget& target,
                             const EncodeContext& context) const override;

  Result<motion::Clip> decode(const motion::Skeleton& skeleton, ByteView header,
                              std::span<const ModelRef> models, std::span<const BlockRef> blocks,
                              std::size_t total_frames, std::size_t first,
                              std::size_t count) const override;

 private:
  ReferenceOptions options_;
};

}  // namespace mocarc::codec
