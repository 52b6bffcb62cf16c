// Pose features for search by example (after Krüger et al. 2010: end effectors relative to the
// root). A few times a second, each sample holds
//   - the head, hands and feet relative to the root, in the root's heading frame (x: the body's
//     left, y: up, z: forward; rotation about the vertical and translation removed, left and
//     right kept apart: the frame is right-handed, so a mirrored motion does not map onto itself),
//   - the root's displacement to the next sample in that frame, and its heading change,
// lengths divided by the body's size (root-to-head plus root-to-foot chain lengths of the rest
// pose), so that skeletons of different sizes and units compare. Stored as int8 (docs/search.md).
#pragma once

#include <cstdint>
#include <vector>

#include "core/bytes.h"
#include "core/error.h"
#include "motion/clip.h"
#include "motion/skeleton.h"
#include "search/body_roles.h"

namespace mocarc::search {

inline constexpr double kSampleStepS = 0.2;  // 5 samples per second of motion
// Per sample: 5 effectors x 3, root displacement x 3, heading change.
inline constexpr int kFeatureDims = 19;
inline constexpr int kEffectorDims = 15;
// Quantisation steps: body sizes for lengths, radians for the heading change.
inline constexpr double kLengthStep = 0.01;
inline constexpr double kHeadingStep = 3.14159265358979323846 / 127.0;

struct FeatureSequence {
  RoleMap roles;  // the joints the features were computed from
  std::int32_t samples = 0;
  // samples x kFeatureDims, sample-major, each value a multiple of its quantisation step.
  std::vector<std::int8_t> values;
  const std::int8_t* sample(std::int32_t i) const { return values.data() + i * kFeatureDims; }
};

// Sample i is frame round(i kSampleStepS / frame_time_s), for every i with that frame in the clip.
std::int32_t sample_count(std::int64_t frames, double frame_time_s);
// The first sample at or after `frame`.
std::int32_t sample_at_frame(std::int64_t frame, double frame_time_s);
std::int64_t frame_of_sample(std::int32_t sample, double frame_time_s);

// The clip's features; a skeleton whose rest pose gives no up direction, side or size (all joints
// at one point) is a kInvalidInput error.
Result<FeatureSequence> compute_features(const motion::Skeleton& skeleton, const motion::Clip& clip,
                                         const RoleMap& roles);

// The stored form: a framed blob (core/blob.h, kind kSearchFeatures, version 1) holding the
// role joints, the sample count, the dimension count and the values: per dimension, each the
// difference from the sample before (mod 256), zstd-compressed.
Bytes encode_features(const FeatureSequence& features);
Result<FeatureSequence> decode_features(ByteView blob, std::string_view what);
inline constexpr std::uint16_t kFeatureFormatVersion = 1;

}  // namespace mocarc::search
