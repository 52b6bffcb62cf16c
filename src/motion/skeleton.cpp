#include "motion/skeleton.h"

#include <cmath>
#include <string>
#include <unordered_set>

#include "core/blob.h"

namespace mocarc::motion {

namespace {
constexpr std::uint16_t kSkeletonFormatVersion = 1;

Error invalid(const std::string& message) { return make_error(ErrorCode::kInvalidInput, message); }
}  // namespace

const char* channel_name(ChannelType c) {
  static constexpr const char* kNames[] = {"Xposition", "Yposition", "Zposition",
                                           "Xrotation", "Yrotation", "Zrotation"};
  return kNames[static_cast<int>(c)];
}

int Skeleton::channel_count() const {
  int n = 0;
  for (const Joint& j : joints) n += static_cast<int>(j.channels.size());
  return n;
}

int Skeleton::find(std::string_view name) const {
  for (int i = 0; i < joint_count(); ++i) {
    if (joints[i].name == name) return i;
  }
  return -1;
}

RotationOrder Skeleton::rotation_order(int joint) const {
  RotationOrder order;
  for (ChannelType c : joints[joint].channels) {
    if (is_rotation(c) && order.count < 3)
      order.axes[order.count++] = static_cast<std::int8_t>(channel_axis(c));
  }
  return order;
}

bool Skeleton::has_translation(int joint) const {
  for (ChannelType c : joints[joint].channels) {
    if (!is_rotation(c)) return true;
  }
  return false;
}

std::vector<int> Skeleton::translated_joints() const {
  std::vector<int> out;
  for (int j = 0; j < joint_count(); ++j) {
    if (has_translation(j)) out.push_back(j);
  }
  return out;
}

int Skeleton::point_count() const {
  int n = joint_count();
  for (const Joint& j : joints) n += j.end_site ? 1 : 0;
  return n;
}

Status Skeleton::validate() const {
  if (joints.empty()) return invalid("skeleton has no joints");
  if (joint_count() > SkeletonLimits::kMaxJoints) {
    return invalid("skeleton has " + std::to_string(joint_count()) + " joints, over the cap of " +
                   std::to_string(SkeletonLimits::kMaxJoints));
  }
  std::unordered_set<std::string_view> names;
  std::vector<int> depth(joints.size(), 0);
  for (int i = 0; i < joint_count(); ++i) {
    const Joint& j = joints[i];
    const std::string who = "joint " + std::to_string(i) + " ('" + j.name + "')";
    if (j.name.empty()) return invalid("joint " + std::to_string(i) + " has an empty name");
    if (static_cast<int>(j.name.size()) > SkeletonLimits::kMaxNameLength) {
      return invalid("joint " + std::to_string(i) + " name is longer than " +
                     std::to_string(SkeletonLimits::kMaxNameLength) + " bytes");
    }
    for (unsigned char ch : j.name) {
      if (ch < 0x20 || ch == 0x7f)
        return invalid("joint " + std::to_string(i) + " name holds a control character");
      // A BVH written of it would end the name at the brace (io/bvh_writer.h).
      if (ch == '{' || ch == '}')
        return invalid("joint " + std::to_string(i) + " name holds a brace");
    }
    if (!names.insert(j.name).second) return invalid("duplicate joint name '" + j.name + "'");
    if (i == 0 && j.parent != -1) return invalid(who + " is first but has a parent");
    if (i > 0 && (j.parent < 0 || j.parent >= i)) {
      return invalid(who + " has parent " + std::to_string(j.parent) +
                     "; parents must precede children and only the first joint is a root");
    }
    if (i > 0) {
      depth[i] = depth[j.parent] + 1;
      if (depth[i] > SkeletonLimits::kMaxDepth) {
        return invalid(who + " is deeper than the cap of " +
                       std::to_string(SkeletonLimits::kMaxDepth));
      }
    }
    if (!j.offset.allFinite() || (j.end_site && !j.end_site->allFinite())) {
      return invalid(who + " has a non-finite offset");
    }
    if (static_cast<int>(j.channels.size()) > SkeletonLimits::kMaxChannelsPerJoint) {
      return invalid(who + " has more than 6 channels");
    }
    bool seen[6] = {false, false, false, false, false, false};
    for (ChannelType c : j.channels) {
      const int index = static_cast<int>(c);
      if (index < 0 || index > 5) return invalid(who + " has an unknown channel type");
      if (seen[index]) return invalid(who + " lists channel " + channel_name(c) + " twice");
      seen[index] = true;
    }
  }
  return Status::success();
}

Bytes Skeleton::serialize() const {
  ByteWriter w;
  w.varint(joints.size());
  for (const Joint& j : joints) {
    w.string(j.name);
    w.svarint(j.parent);
    for (int a = 0; a < 3; ++a) w.f64(j.offset[a]);
    w.u8(static_cast<std::uint8_t>(j.channels.size()));
    for (ChannelType c : j.channels) w.u8(static_cast<std::uint8_t>(c));
    w.u8(j.end_site ? 1 : 0);
    if (j.end_site) {
      for (int a = 0; a < 3; ++a) w.f64((*j.end_site)[a]);
    }
  }
  return frame_blob(BlobKind::kSkeleton, kSkeletonFormatVersion, w.buffer());
}

Result<Skeleton> Skeleton::deserialize(ByteView bytes) {
  auto opened = open_blob(bytes, BlobKind::kSkeleton, kSkeletonFormatVersion, "skeleton");
  if (!opened) return opened.error();
  ByteReader r(opened->payload, "skeleton");
  std::uint64_t count = 0;
  if (!r.varint(count)) return r.error();
  // Each joint takes at least 29 bytes, which caps the count by what the bytes can hold.
  if (count > static_cast<std::uint64_t>(SkeletonLimits::kMaxJoints) ||
      count * 29 > r.remaining()) {
    r.fail("joint count " + std::to_string(count) + " is impossible");
    return r.error();
  }
  Skeleton s;
  s.joints.resize(count);
  for (Joint& j : s.joints) {
    std::int64_t parent = 0;
    std::uint8_t channel_count = 0, has_end = 0;
    if (!r.string(j.name, SkeletonLimits::kMaxNameLength) || !r.svarint(parent)) return r.error();
    for (int a = 0; a < 3; ++a) {
      if (!r.f64(j.offset[a])) return r.error();
    }
    if (!r.u8(channel_count)) return r.error();
    if (channel_count > SkeletonLimits::kMaxChannelsPerJoint) {
      r.fail("joint has " + std::to_string(channel_count) + " channels");
      return r.error();
    }
    for (int c = 0; c < channel_count; ++c) {
      std::uint8_t type = 0;
      if (!r.u8(type)) return r.error();
      if (type > 5) {
        r.fail("unknown channel type " + std::to_string(type));
        return r.error();
      }
      j.channels.push_back(static_cast<ChannelType>(type));
    }
    if (!r.u8(has_end)) return r.error();
    if (has_end) {
      Eigen::Vector3d e;
      for (int a = 0; a < 3; ++a) {
        if (!r.f64(e[a])) return r.error();
      }
      j.end_site = e;
    }
    if (parent < -1 || parent > SkeletonLimits::kMaxJoints) {
      r.fail("parent index out of range");
      return r.error();
    }
    j.parent = static_cast<int>(parent);
  }
  if (!r.at_end()) {
    r.fail("trailing bytes");
    return r.error();
  }
  if (Status st = s.validate(); !st)
    return make_error(ErrorCode::kCorrupt, "skeleton: " + st.error().message);
  return s;
}

bool Skeleton::operator==(const Skeleton& other) const {
  if (joints.size() != other.joints.size()) return false;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const Joint& a = joints[i];
    const Joint& b = other.joints[i];
    if (a.name != b.name || a.parent != b.parent || a.offset != b.offset ||
        a.channels != b.channels || a.end_site.has_value() != b.end_site.has_value() ||
        (a.end_site && *a.end_site != *b.end_site)) {
      return false;
    }
  }
  return true;
}

}  // namespace mocarc::motion
