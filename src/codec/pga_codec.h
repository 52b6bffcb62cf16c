// The PGA codec (Tournier et al. 2008): a pose model of principal geodesics per clip, pyramid-
// coded trajectories (Rahman et al. 2005), and, under a tolerance, pyramid-coded rotation
// residuals that bound the error on every frame. docs/codec.md maps it to the paper.
//
// Per clip (header): the governed joints (every non-root joint with rotation channels), the
// model mu, v_1..v_k and variances (quantised), the variant, the steps, constant translations.
// Per block of about two seconds, independently decodable, one blob per stream:
//   "root"         root position (R^3 pyramid) and orientation (SO(3) pyramid)
//   "coefficients" variant kCoefficients: the k PGA coordinates t (R^k pyramid)
//   "end_joints"   variant kIk: global positions of the extremities (R^3m pyramid); the decoder
//                  solves t by IK in the PGA subspace (the paper's decoding)
//   "translations" animated translations of non-root joints (R^3m pyramid), when they vary
//   "residuals"    tangent corrections log(base^-1 q) per governed joint (R^3n pyramid), when the
//                  target is a tolerance
// Header blob BlobKind::kPgaHeader and block blobs BlobKind::kPgaBlock, format version 1.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "codec/codec.h"

namespace mocarc::codec {

inline constexpr std::uint16_t kPgaFormatVersion = 1;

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
  std::vector<int> candidate_components = {3, 5, 8, 12, 16};
  std::vector<int> tolerance_components = {0, 3, 6};
  // Under a distortion target, how many of the finest pyramid levels the search may omit.
  int max_dropped_levels = 3;
  int zstd_level = 19;
  int search_zstd_level = 3;
  double block_seconds = 2.0;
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

  Result<EncodedClip> encode(const motion::Skeleton& skeleton, const motion::Clip& clip,
                             const ErrorTarget& target) const override;

  Result<motion::Clip> decode(const motion::Skeleton& skeleton, ByteView header,
                              std::span<const BlockRef> blocks, std::size_t total_frames,
                              std::size_t first, std::size_t count) const override;

  // The variant and number of geodesics a header records.
  static Result<PgaStats> inspect(ByteView header);

 private:
  PgaOptions options_;
};

}  // namespace mocarc::codec
