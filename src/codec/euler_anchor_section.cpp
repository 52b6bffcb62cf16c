#include "codec/euler_anchor_section.h"

#include <cmath>
#include <string>

namespace mocarc::codec {

namespace {

// Where an anchor may sit: after the one before (frame, then joint), on a frame of the clip and
// a joint with rotation channels, with references in range. Empty when it may.
std::string misplaced(const motion::Skeleton& skeleton, std::size_t frames,
                      const motion::EulerAnchor* before, const motion::EulerAnchor& a) {
  if (a.frame >= frames)
    return "frame " + std::to_string(a.frame) + " is past the clip's " + std::to_string(frames);
  if (a.joint >= static_cast<std::uint32_t>(skeleton.joint_count()))
    return "joint " + std::to_string(a.joint) + " is not in the skeleton";
  const int count = skeleton.rotation_order(static_cast<int>(a.joint)).count;
  if (count == 0) return "joint " + skeleton.joints[a.joint].name + " has no rotation channels";
  if (before && (a.frame < before->frame || (a.frame == before->frame && a.joint <= before->joint)))
    return "out of order";
  for (int s = 0; s < 3; ++s) {
    const double limit = s < count ? motion::kMaxAnchorDegrees + motion::kAnchorStepDegrees : 0.0;
    if (std::abs(static_cast<double>(a.degrees[s])) > limit)
      return "reference angle " + std::to_string(a.degrees[s]) + " out of range";
    if (a.degrees[s] % motion::kAnchorStepDegrees != 0)
      return "reference angle " + std::to_string(a.degrees[s]) + " is not a multiple of " +
             std::to_string(motion::kAnchorStepDegrees);
  }
  return {};
}

}  // namespace

Status check_euler_anchors(const motion::Skeleton& skeleton, std::size_t frames,
                           std::span<const motion::EulerAnchor> anchors, std::string_view who) {
  for (std::size_t i = 0; i < anchors.size(); ++i) {
    const std::string why =
        misplaced(skeleton, frames, i > 0 ? &anchors[i - 1] : nullptr, anchors[i]);
    if (!why.empty()) {
      return make_error(ErrorCode::kInvalidInput,
                        std::string(who) + ": Euler anchor " + std::to_string(i) + ": " + why);
    }
  }
  return Status::success();
}

void write_euler_anchors(ByteWriter& w, const motion::Skeleton& skeleton,
                         std::span<const motion::EulerAnchor> anchors) {
  w.varint(anchors.size());
  const motion::EulerAnchor* before = nullptr;
  for (const motion::EulerAnchor& a : anchors) {
    const std::uint32_t frame_delta = a.frame - (before ? before->frame : 0);
    w.varint(frame_delta);
    w.varint(before && frame_delta == 0 ? a.joint - before->joint - 1 : a.joint);
    const int count = skeleton.rotation_order(static_cast<int>(a.joint)).count;
    for (int s = 0; s < count; ++s) w.svarint(a.degrees[s] / motion::kAnchorStepDegrees);
    before = &a;
  }
}

std::size_t euler_anchors_bytes(const motion::Skeleton& skeleton,
                                std::span<const motion::EulerAnchor> anchors) {
  ByteWriter w;
  write_euler_anchors(w, skeleton, anchors);
  return w.size();
}

Result<std::vector<motion::EulerAnchor>> read_euler_anchors(ByteReader& r,
                                                            const motion::Skeleton& skeleton,
                                                            std::size_t frames,
                                                            std::string_view where) {
  auto corrupt = [&](const std::string& m) {
    return make_error(ErrorCode::kCorrupt, std::string(where) + ": Euler anchors: " + m);
  };
  std::uint64_t count = 0;
  if (!r.varint(count)) return r.error();
  // Every anchor takes at least 3 bytes: a count beyond the bytes left cannot be, and must not
  // size an allocation.
  if (count > r.remaining() / 3) return corrupt(std::to_string(count) + " anchors is too many");
  std::vector<motion::EulerAnchor> out;
  out.reserve(count);
  for (std::uint64_t i = 0; i < count; ++i) {
    std::uint64_t frame_delta = 0, joint = 0;
    if (!r.varint(frame_delta) || !r.varint(joint)) return r.error();
    const motion::EulerAnchor* before = out.empty() ? nullptr : &out.back();
    const std::uint64_t frame = (before ? before->frame : 0) + frame_delta;
    if (before && frame_delta == 0) joint += before->joint + 1;
    if (frame >= frames || joint >= static_cast<std::uint64_t>(skeleton.joint_count()))
      return corrupt("anchor " + std::to_string(i) + " at frame " + std::to_string(frame) +
                     ", joint " + std::to_string(joint) + " is outside the clip");
    motion::EulerAnchor a;
    a.frame = static_cast<std::uint32_t>(frame);
    a.joint = static_cast<std::uint32_t>(joint);
    const int channels = skeleton.rotation_order(static_cast<int>(joint)).count;
    for (int s = 0; s < channels; ++s) {
      std::int64_t steps = 0;
      if (!r.svarint(steps)) return r.error();
      const double degrees = static_cast<double>(steps) * motion::kAnchorStepDegrees;
      if (std::abs(degrees) > motion::kMaxAnchorDegrees + motion::kAnchorStepDegrees)
        return corrupt("anchor " + std::to_string(i) + ": reference angle " +
                       std::to_string(degrees) + " out of range");
      a.degrees[s] = static_cast<std::int32_t>(steps * motion::kAnchorStepDegrees);
    }
    const std::string why = misplaced(skeleton, frames, before, a);
    if (!why.empty()) return corrupt("anchor " + std::to_string(i) + ": " + why);
    out.push_back(a);
  }
  return out;
}

}  // namespace mocarc::codec
