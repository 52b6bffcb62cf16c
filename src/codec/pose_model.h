// A stored PGA pose model: the intrinsic mean and principal geodesics of a set of poses,
// quantised as the archive keeps it, in a blob of its own (BlobKind::kPoseModel, format version
// 2) that segments of many clips refer to by content hash. Payload: joint count, component count,
// the mean's rotation vectors in kMeanStep and the directions in kDirectionStep (each a
// zstd-coded symbol array, codec/symbol_coding.h), then the variances as f32. Models are offered
// for reuse to skeletons of the same topology (joint names, parents and channel layout; offsets
// may differ).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/bytes.h"
#include "core/error.h"
#include "math/pga.h"
#include "motion/skeleton.h"

namespace mocarc::codec {

inline constexpr std::uint16_t kPoseModelFormatVersion = 2;
// Quantisation of the unit principal directions.
inline constexpr double kDirectionStep = 1.0 / 4096;
// Quantisation of the mean's rotation vectors, in radians: rounding each axis to 2^-14 rad turns
// a joint by at most 5.3e-5 rad (0.05 mm at 1 m), and residuals are coded about the dequantised
// mean.
inline constexpr double kMeanStep = 1.0 / 16384;

// The model as stored: what encoder and decoder both dequantise.
struct QuantisedPoseModel {
  std::vector<float> mean_rotvec;  // 3n: log of each joint's mean rotation, multiples of kMeanStep
  std::vector<std::int32_t> direction_symbols;  // 3n x K, column-major, in kDirectionStep
  std::vector<float> variances;                 // K

  int joint_count() const { return static_cast<int>(mean_rotvec.size() / 3); }
  int component_count() const { return static_cast<int>(variances.size()); }
  // The leading k components (k <= component_count()).
  QuantisedPoseModel truncated(int k) const;
  // The model over `governed` (n joints) that both sides use.
  math::PgaModel dequantise(const std::vector<int>& governed) const;
};

QuantisedPoseModel quantise(const math::PgaModel& model);

// The framed blob, and its parse; a model for another number of joints is refused.
Bytes write_pose_model(const QuantisedPoseModel& model);
Result<QuantisedPoseModel> read_pose_model(ByteView blob, std::string_view what);

// 32 hex digits identifying what a pose model's rotations mean: names, parents, rotation
// channels. Skeletons of one topology share models.
std::string topology_hash(const motion::Skeleton& skeleton);

// A model offered to the encoder for reuse, parsed once.
struct SharedPoseModel {
  std::string content_hash;  // content_hash_hex of `blob`
  std::string topology_hash;
  Bytes blob;
  QuantisedPoseModel quantised;
};

// Parses a stored model for reuse; the hashes are those the archive recorded.
Result<std::shared_ptr<const SharedPoseModel>> make_shared_pose_model(Bytes blob,
                                                                      std::string topology_hash);

}  // namespace mocarc::codec
