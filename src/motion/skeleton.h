// The skeleton of a clip: joints in depth-first order (a parent always precedes its children),
// their rest offsets and the channel layout of the source file, kept so that export reproduces it.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/bytes.h"
#include "core/error.h"

namespace mocarc::motion {

enum class ChannelType : std::uint8_t {
  kXposition = 0,
  kYposition = 1,
  kZposition = 2,
  kXrotation = 3,
  kYrotation = 4,
  kZrotation = 5,
};

inline bool is_rotation(ChannelType c) { return static_cast<int>(c) >= 3; }
// 0, 1 or 2 for X, Y, Z.
inline int channel_axis(ChannelType c) { return static_cast<int>(c) % 3; }
// "Xposition" ... "Zrotation", as BVH spells them.
const char* channel_name(ChannelType c);

struct Joint {
  std::string name;
  int parent = -1;                                   // index into Skeleton::joints, -1 for the root
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // rest translation from the parent
  std::vector<ChannelType> channels;                 // the source's layout, in file order
  std::optional<Eigen::Vector3d> end_site;           // End Site offset, where the file has one
};

// The axes of a joint's rotation channels in file order: R = R_axes[0] * R_axes[1] * R_axes[2].
struct RotationOrder {
  std::int8_t axes[3] = {0, 0, 0};
  int count = 0;
};

// Caps that every reader enforces, so that hostile input cannot demand huge allocations.
struct SkeletonLimits {
  static constexpr int kMaxJoints = 1024;
  static constexpr int kMaxDepth = 256;
  static constexpr int kMaxNameLength = 256;
  static constexpr int kMaxChannelsPerJoint = 6;
};

class Skeleton {
 public:
  std::vector<Joint> joints;

  int joint_count() const { return static_cast<int>(joints.size()); }
  // Channels of one source frame, summed over joints.
  int channel_count() const;
  // Index of the joint named `name`, or -1.
  int find(std::string_view name) const;
  RotationOrder rotation_order(int joint) const;
  // True when the joint has at least one position channel (its translation is animated).
  bool has_translation(int joint) const;
  // Joints with position channels, ascending.
  std::vector<int> translated_joints() const;
  // Points whose global positions the error measures: every joint, then every End Site.
  int point_count() const;

  // Checks the structural invariants (parents precede children, names unique and clean,
  // channel lists valid, caps). Readers call it; data from storage is checked with it too.
  Status validate() const;

  // Canonical bytes, the basis of skeleton deduplication by content.
  Bytes serialize() const;
  static Result<Skeleton> deserialize(ByteView bytes);

  bool operator==(const Skeleton& other) const;
};

}  // namespace mocarc::motion
