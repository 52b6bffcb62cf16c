// What the skeleton fixes for the PGA codec: derived alike by encoder and decoder.
#pragma once

#include <vector>

#include "math/ik.h"
#include "motion/skeleton.h"

namespace mocarc::codec::pga {

struct SkeletonLayout {
  std::vector<int> governed;       // non-root joints with rotation channels
  std::vector<int> subset_joints;  // joints with 1 or 2 rotation channels
  std::vector<int> parents;
  std::vector<math::IkTarget> targets;  // the extremities: every leaf (its End Site if any)
  int root_slot = -1;                   // translated slot of joint 0, or -1
  std::vector<int> other_slots;         // translated slots of the other joints
  std::vector<int> slot_joint;          // joint of each translated slot
};

SkeletonLayout layout_of(const motion::Skeleton& s);

}  // namespace mocarc::codec::pga
