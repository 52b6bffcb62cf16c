// An editable clip: per-frame local joint rotations as unit quaternions and the local
// translations of the joints that have position channels. Lengths are in the source's units.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <vector>

#include "motion/euler_anchor.h"

namespace mocarc::motion {

struct Clip {
  double frame_time_s = 0.0;
  std::size_t frame_count = 0;
  int joint_count = 0;
  // Joints with position channels, ascending (Skeleton::translated_joints()).
  std::vector<int> translated_joints;
  // Frame-major: rotations[f * joint_count + j]. Identity for joints without rotation channels.
  std::vector<Eigen::Quaterniond> rotations;
  // Frame-major: translations[f * translated_joints.size() + k], the full local translation of
  // joint translated_joints[k] (axes without a position channel keep the rest offset).
  std::vector<Eigen::Vector3d> translations;
  // How its rotations are written as Euler channels: ascending by frame, then joint.
  std::vector<EulerAnchor> euler_anchors;

  const Eigen::Quaterniond* frame_rotations(std::size_t f) const {
    return rotations.data() + f * joint_count;
  }
  Eigen::Quaterniond* frame_rotations(std::size_t f) { return rotations.data() + f * joint_count; }
  const Eigen::Vector3d* frame_translations(std::size_t f) const {
    return translations.data() + f * translated_joints.size();
  }
  Eigen::Vector3d* frame_translations(std::size_t f) {
    return translations.data() + f * translated_joints.size();
  }

  double duration_s() const { return frame_time_s * static_cast<double>(frame_count); }

  // Sizes the arrays for `frames` frames, rotations set to identity, translations to zero.
  void resize(std::size_t frames);
  // Frames [first, first + count) as a new clip.
  Clip slice(std::size_t first, std::size_t count) const;
  // Appends frames [first, first + count) of `other`, a clip of the same skeleton.
  void append(const Clip& other, std::size_t first, std::size_t count);
};

}  // namespace mocarc::motion
