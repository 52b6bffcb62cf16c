#include "search/pose_features.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "codec/entropy.h"
#include "core/blob.h"
#include "motion/kinematics.h"

namespace mocarc::search {

namespace {

constexpr double kEpsilon = 1e-9;
constexpr Role kEffectors[5] = {Role::kHead, Role::kLeftHand, Role::kRightHand, Role::kLeftFoot,
                                Role::kRightFoot};
// Caps for hostile blobs: a day of motion at 5 samples per second.
constexpr std::uint32_t kMaxSamples = 24u * 3600u * 5u;

std::int8_t quantise(double value, double step) {
  const double q = std::round(value / step);
  return static_cast<std::int8_t>(std::clamp(q, -127.0, 127.0));
}

// Rest-pose global positions: every rotation the identity.
std::vector<Eigen::Vector3d> rest_positions(const motion::Skeleton& s) {
  std::vector<Eigen::Vector3d> p(s.joints.size());
  for (std::size_t j = 0; j < s.joints.size(); ++j) {
    const int parent = s.joints[j].parent;
    p[j] = (parent < 0 ? Eigen::Vector3d::Zero() : p[parent]) + s.joints[j].offset;
  }
  return p;
}

// Sum of offset lengths on the tree path between joints a and b.
double chain_length(const motion::Skeleton& s, int a, int b) {
  double length = 0.0;
  while (a != b) {
    // Parents precede children: the deeper index climbs first, until both meet.
    if (a > b) {
      length += s.joints[a].offset.norm();
      a = s.joints[a].parent;
    } else {
      length += s.joints[b].offset.norm();
      b = s.joints[b].parent;
    }
    if (a < 0 || b < 0) break;
  }
  return length;
}

// The axis (with sign) closest to `v`.
Eigen::Vector3d snap_to_axis(const Eigen::Vector3d& v) {
  Eigen::Index axis = 0;
  v.cwiseAbs().maxCoeff(&axis);
  Eigen::Vector3d out = Eigen::Vector3d::Zero();
  out[axis] = v[axis] < 0 ? -1.0 : 1.0;
  return out;
}

// The body's left direction at a sample, on the ground plane; `fallback` where it stands upright.
Eigen::Vector3d ground_left(const Eigen::Vector3d& left, const Eigen::Vector3d& up,
                            const Eigen::Vector3d& fallback) {
  const Eigen::Vector3d flat = left - left.dot(up) * up;
  const double n = flat.norm();
  return n > 1e-6 ? Eigen::Vector3d(flat / n) : fallback;
}

}  // namespace

std::int32_t sample_count(std::int64_t frames, double frame_time_s) {
  if (frames <= 0) return 0;
  if (!(frame_time_s > 0.0)) return 1;
  const double last_s = static_cast<double>(frames - 1) * frame_time_s;
  // Samples whose frame, rounded, is still in the clip.
  std::int64_t n = static_cast<std::int64_t>(std::floor(last_s / kSampleStepS + 1e-9)) + 1;
  while (frame_of_sample(static_cast<std::int32_t>(n), frame_time_s) <= frames - 1 &&
         n < kMaxSamples)
    ++n;
  return static_cast<std::int32_t>(std::min<std::int64_t>(n, kMaxSamples));
}

std::int32_t sample_at_frame(std::int64_t frame, double frame_time_s) {
  if (!(frame_time_s > 0.0) || frame <= 0) return 0;
  std::int32_t i = static_cast<std::int32_t>(
      std::floor(static_cast<double>(frame) * frame_time_s / kSampleStepS));
  while (frame_of_sample(i, frame_time_s) < frame) ++i;
  return i;
}

std::int64_t frame_of_sample(std::int32_t sample, double frame_time_s) {
  if (!(frame_time_s > 0.0)) return 0;
  return std::llround(static_cast<double>(sample) * kSampleStepS / frame_time_s);
}

Result<FeatureSequence> compute_features(const motion::Skeleton& skeleton, const motion::Clip& clip,
                                         const RoleMap& roles) {
  const auto rest = rest_positions(skeleton);
  const int root = roles[Role::kRoot];
  const double body_size = chain_length(skeleton, root, roles[Role::kHead]) +
                           0.5 * (chain_length(skeleton, root, roles[Role::kLeftFoot]) +
                                  chain_length(skeleton, root, roles[Role::kRightFoot]));
  if (!(body_size > kEpsilon) || !std::isfinite(body_size)) {
    return make_error(ErrorCode::kInvalidInput,
                      "the rest pose has no size (the root, head and feet are at one point)");
  }
  const Eigen::Vector3d feet_rest =
      0.5 * (rest[roles[Role::kLeftFoot]] + rest[roles[Role::kRightFoot]]);
  const Eigen::Vector3d up_rest = rest[roles[Role::kHead]] - feet_rest;
  if (up_rest.norm() < 1e-6 * body_size) {
    return make_error(ErrorCode::kInvalidInput,
                      "the rest pose gives no up direction (the head is level with the feet)");
  }
  const Eigen::Vector3d up = snap_to_axis(up_rest);
  // The body's left in the rest pose, carried by the root's rotation at each sample.
  const Eigen::Vector3d left_raw = rest[roles[Role::kLeftHand]] + rest[roles[Role::kLeftFoot]] -
                                   rest[roles[Role::kRightHand]] - rest[roles[Role::kRightFoot]];
  const Eigen::Vector3d left_rest_flat = left_raw - left_raw.dot(up) * up;
  if (left_rest_flat.norm() < 1e-6 * body_size) {
    return make_error(ErrorCode::kInvalidInput,
                      "the rest pose gives no left and right (the hands and feet are centred)");
  }
  const Eigen::Vector3d left_rest = left_rest_flat.normalized();
  // Joints from the skeleton's root down to the body's root: their rotations make its own.
  std::vector<int> root_path;
  for (int j = root; j >= 0; j = skeleton.joints[j].parent) root_path.push_back(j);
  std::reverse(root_path.begin(), root_path.end());

  FeatureSequence out;
  out.roles = roles;
  out.samples = sample_count(static_cast<std::int64_t>(clip.frame_count), clip.frame_time_s);
  out.values.assign(static_cast<std::size_t>(out.samples) * kFeatureDims, 0);
  const motion::ForwardKinematics fk(skeleton);
  std::vector<Eigen::Vector3d> points(static_cast<std::size_t>(fk.point_count()));
  std::vector<Eigen::Vector3d> root_at(out.samples), left_at(out.samples);
  Eigen::Vector3d previous_left = ground_left(left_rest, up, left_rest);
  for (std::int32_t i = 0; i < out.samples; ++i) {
    const auto frame = static_cast<std::size_t>(std::min<std::int64_t>(
        frame_of_sample(i, clip.frame_time_s), static_cast<std::int64_t>(clip.frame_count) - 1));
    fk.positions(clip, frame, points.data());
    Eigen::Quaterniond root_rotation = Eigen::Quaterniond::Identity();
    for (int j : root_path) root_rotation = root_rotation * clip.frame_rotations(frame)[j];
    const Eigen::Vector3d x = ground_left(root_rotation * left_rest, up, previous_left);
    previous_left = x;
    const Eigen::Vector3d z = x.cross(up);
    root_at[i] = points[root];
    left_at[i] = x;
    std::int8_t* v = out.values.data() + static_cast<std::size_t>(i) * kFeatureDims;
    for (int e = 0; e < 5; ++e) {
      const Eigen::Vector3d d = (points[roles[kEffectors[e]]] - points[root]) / body_size;
      v[3 * e + 0] = quantise(d.dot(x), kLengthStep);
      v[3 * e + 1] = quantise(d.dot(up), kLengthStep);
      v[3 * e + 2] = quantise(d.dot(z), kLengthStep);
    }
  }
  // The root's motion to the next sample, in this sample's heading frame; the last sample
  // repeats the one before it.
  for (std::int32_t i = 0; i + 1 < out.samples; ++i) {
    const Eigen::Vector3d& x = left_at[i];
    const Eigen::Vector3d z = x.cross(up);
    const Eigen::Vector3d d = (root_at[i + 1] - root_at[i]) / body_size;
    const double turn = std::atan2(x.cross(left_at[i + 1]).dot(up), x.dot(left_at[i + 1]));
    std::int8_t* v = out.values.data() + static_cast<std::size_t>(i) * kFeatureDims;
    v[15] = quantise(d.dot(x), kLengthStep);
    v[16] = quantise(d.dot(up), kLengthStep);
    v[17] = quantise(d.dot(z), kLengthStep);
    v[18] = quantise(turn, kHeadingStep);
  }
  if (out.samples >= 2) {
    std::int8_t* last =
        out.values.data() + static_cast<std::size_t>(out.samples - 1) * kFeatureDims;
    std::copy(last - kFeatureDims + 15, last - kFeatureDims + kFeatureDims, last + 15);
  }
  return out;
}

Bytes encode_features(const FeatureSequence& features) {
  ByteWriter w;
  for (int joint : features.roles.joint) w.u16(static_cast<std::uint16_t>(joint));
  w.u32(static_cast<std::uint32_t>(features.samples));
  w.u8(static_cast<std::uint8_t>(kFeatureDims));
  // Each value as its difference from the sample before (mod 256), dimension-major, then zstd:
  // slow-moving values become runs of small numbers.
  Bytes deltas(features.values.size());
  std::size_t at = 0;
  for (int k = 0; k < kFeatureDims; ++k) {
    std::uint8_t previous = 0;
    for (std::int32_t i = 0; i < features.samples; ++i) {
      const auto v = static_cast<std::uint8_t>(features.sample(i)[k]);
      deltas[at++] = static_cast<std::uint8_t>(v - previous);
      previous = v;
    }
  }
  w.bytes(codec::zstd_compress(deltas));
  return frame_blob(BlobKind::kSearchFeatures, kFeatureFormatVersion, w.buffer());
}

Result<FeatureSequence> decode_features(ByteView blob, std::string_view what) {
  auto opened = open_blob(blob, BlobKind::kSearchFeatures, kFeatureFormatVersion, what);
  if (!opened) return opened.error();
  ByteReader r(opened->payload, std::string(what));
  FeatureSequence out;
  for (int& joint : out.roles.joint) {
    std::uint16_t j = 0;
    if (!r.u16(j)) return make_error(ErrorCode::kCorrupt, std::string(what) + ": truncated roles");
    joint = j;
  }
  std::uint32_t samples = 0;
  std::uint8_t dims = 0;
  if (!r.u32(samples) || !r.u8(dims)) {
    return make_error(ErrorCode::kCorrupt, std::string(what) + ": truncated feature header");
  }
  if (dims != kFeatureDims || samples > kMaxSamples) {
    return make_error(ErrorCode::kCorrupt, std::string(what) + ": " + std::to_string(samples) +
                                               " samples of " + std::to_string(dims) +
                                               " values (expected at most " +
                                               std::to_string(kMaxSamples) + " of " +
                                               std::to_string(kFeatureDims) + ")");
  }
  const std::size_t count = static_cast<std::size_t>(samples) * dims;
  ByteView rest;
  if (!r.bytes(r.remaining(), rest)) {
    return make_error(ErrorCode::kCorrupt, std::string(what) + ": truncated values");
  }
  auto deltas = codec::zstd_decompress(rest, count, what);
  if (!deltas) return make_error(ErrorCode::kCorrupt, deltas.error().message);
  if (deltas->size() != count) {
    return make_error(ErrorCode::kCorrupt, std::string(what) + ": " +
                                               std::to_string(deltas->size()) + " values, expected " +
                                               std::to_string(count));
  }
  out.samples = static_cast<std::int32_t>(samples);
  out.values.resize(count);
  std::size_t at = 0;
  for (int k = 0; k < kFeatureDims; ++k) {
    std::uint8_t previous = 0;
    for (std::int32_t i = 0; i < out.samples; ++i) {
      previous = static_cast<std::uint8_t>(previous + (*deltas)[at++]);
      out.values[static_cast<std::size_t>(i) * kFeatureDims + k] = static_cast<std::int8_t>(previous);
    }
  }
  return out;
}

}  // namespace mocarc::search
