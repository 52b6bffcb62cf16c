// The PGA codec (Tournier et al. 2008): pose models of principal geodesics, pyramid-coded
// trajectories (Rahman et al. 2005), and, under a tolerance, pyramid-coded rotation residuals
// that bound the error on every frame. docs/codec.md maps it to the paper.
//
// A clip is cut into segments (codec/segmentation.h); each segment is coded with a pose model
// (mu, v_1..v_k, variances; codec/pose_model.h) that is its own or one already stored for a
// skeleton of the same topology, whichever costs fewer bytes at the target.
// Header: the models named by content hash; per segment its frame count, model, variant, k, the
// steps of its streams (residual steps per joint axis) and the translation slots that are not the
// skeleton's offsets; then the clip's Euler anchors (codec/euler_anchor_section.h).
// Per block of about eight seconds (at most 1024 frames) of a segment, independently decodable,
// one blob holding a section per stream:
//   "root"         root position (R^3 pyramid) and orientation (SO(3) pyramid)
//   "coefficients" variant kCoefficients: the k PGA coordinates t (R^k pyramid)
//   "end_joints"   variant kIk: global positions of the extremities (R^3m pyramid); the decoder
//                  solves t by IK in the PGA subspace (the paper's decoding)
//   "translations" animated translations of non-root joints (R^3m pyramid), when they vary
//   "residuals"    tangent corrections log(base^-1 q) per governed joint (R^3n pyramid), under a
//                  tolerance and where a distortion target is met more cheaply with them
// Each section is raw varints, zstd, or context-modelled symbols (codec/symbol_coding.h,
// codec/modelled_symbols.h), whichever is smallest.
// Header blob BlobKind::kPgaHeader and block blobs BlobKind::kPgaBlock, format version 8. Formats
// 1 to 7 were never released: their blobs are refused as corrupt (re-ingest the clip).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "codec/codec.h"
#include "codec/segmentation.h"

namespace mocarc::codec {

inline constexpr std::uint16_t kPgaFormatVersion = 8;
// The stream name of every block row (one blob holds all the block's streams;
// block_stream_bytes tells them apart).
inline constexpr std::string_view kPgaBlockStream = "pga";

enum class PgaVariant : std::uint8_t {
  kCoefficients = 0,  // store t; decode p = mu . exp(sum t_j v_j)
  kIk = 1,            // store end-joint trajectories; decode t by IK (the paper's path)
};

struct PgaOptions {
  // Only this variant (default: coefficients, and IK where asked by try_ik and smaller).
  std::optional<PgaVariant> forced_variant;
  bool try_ik = false;
  // Numbers of principal geodesics the rate search tries (capped by the data), for a distortion
  // target and for a tolerance (where residuals carry the precision and the model predicts).
  std::vector<int> candidate_components = {1, 2, 3, 5, 8, 12, 16};
  // Under a tolerance, k = 0: residuals about the mean pose (docs/codec.md, Design decisions:
  // Residuals about the mean pose under a tolerance).
  std::vector<int> tolerance_components = {0};
  // Under a distortion target, how many of the finest pyramid levels the search may omit.
  int max_dropped_levels = 5;
  int zstd_level = 19;
  int search_zstd_level = 3;
  // Blocks of about block_seconds (a power of two frames, at most max_block_frames): a range
  // decodes whole blocks, and every block restarts its pyramids and costs a row.
  double block_seconds = 8.0;
  // 1024 takes 120 fps clips to 8.5 s blocks (docs/codec.md, Design decisions: Blocks of at most
  // 1024 frames).
  std::uint32_t max_block_frames = 1024;
  // When a stored model is offered, a new model's bytes count at this weight against it: a new
  // model is offered to later segments in its turn (1: the segment's bytes alone decide).
  double new_model_weight = 0.5;
  // How many offered models (those that fit the segment best by fit_error, a cheap statistic)
  // are tried, each searched near the segment's own encoding (docs/codec.md, Design decisions:
  // Offered models); a model after the first only when its fit_error is within
  // `shared_model_fit_ratio` times the first's.
  std::size_t shared_model_trials = 2;
  double shared_model_fit_ratio = 1.2;
  // Under a tolerance, raise each joint's rotation step on its own while every frame stays
  // within it (after the common multiplier's search).
  bool refine_steps = true;
  // Under a tolerance at most 5% of the shell distance (of the median bone on joint positions),
  // also try each joint's residual coded about the rotation that restores its original global
  // rotation under its parent as decoded, and keep what codes smaller: an ancestor's error then
  // moves the points below it by a bone's length, not by their whole reach (docs/codec.md,
  // Design decisions: Each joint coded under its decoded parent). The encoder's choice only:
  // the decoder is the same either way.
  bool compensate_ancestors = true;
  // Under a tolerance, then choose the residual symbols of this many of the finest pyramid
  // levels frame by frame: 0, or one step nearer 0, wherever every point of the frame stays
  // within the tolerance (0: every symbol stays rounded). Why 4: docs/codec.md, Design
  // decisions: Four detail levels chosen per frame, in rounds.
  int chosen_detail_levels = 4;
  // A frame's moves towards 0 go in rounds over its joints until a round moves nothing, at most
  // this many. Should the result miss the tolerance, the choice is made again on one level
  // fewer, then on that in one round.
  int detail_choice_rounds = 8;
  // Cut long clips at behaviour changes (otherwise one segment per clip).
  bool segment = true;
  SegmentationOptions segmentation;

  // kUsage, naming the setting, for one outside what the encoder can do (it never clamps).
  Status validate() const;
};

// Where a block's bytes go: its sections by stream kind, and "framing".
struct StreamBytes {
  std::string stream;
  std::size_t bytes = 0;
};

struct PgaStats {
  PgaVariant variant = PgaVariant::kCoefficients;
  int components = 0;
};

class PgaCodec final : public Codec {
 public:
  PgaCodec() = default;
  explicit PgaCodec(PgaOptions options) : options_(std::move(options)) {}

  std::string_view name() const override { return "pga"; }

  using Codec::decode;
  using Codec::encode;

  Result<EncodedClip> encode(const motion::Skeleton& skeleton, const motion::Clip& clip,
                             const ErrorTarget& target,
                             const EncodeContext& context) const override;

  Result<motion::Clip> decode(const motion::Skeleton& skeleton, ByteView header,
                              std::span<const ModelRef> models, std::span<const BlockRef> blocks,
                              std::size_t total_frames, std::size_t first,
                              std::size_t count) const override;

  // The variant and number of geodesics a header records (of its first segment).
  static Result<PgaStats> inspect(ByteView header);
  // The bytes of a block blob by stream.
  static Result<std::vector<StreamBytes>> block_stream_bytes(ByteView block);

 private:
  PgaOptions options_;
};

}  // namespace mocarc::codec
