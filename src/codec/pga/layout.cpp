#include "codec/pga/layout.h"

namespace mocarc::codec::pga {

SkeletonLayout layout_of(const motion::Skeleton& s) {
  SkeletonLayout l;
  std::vector<int> children(s.joint_count(), 0);
  for (int j = 0; j < s.joint_count(); ++j) {
    l.parents.push_back(s.joints[j].parent);
    if (s.joints[j].parent >= 0) ++children[s.joints[j].parent];
  }
  int slot = 0;
  for (int j = 0; j < s.joint_count(); ++j) {
    const motion::RotationOrder order = s.rotation_order(j);
    if (j > 0 && order.count > 0) l.governed.push_back(j);
    if (order.count == 1 || order.count == 2) l.subset_joints.push_back(j);
    if (children[j] == 0 && j > 0) {
      l.targets.push_back({j, s.joints[j].end_site.value_or(Eigen::Vector3d::Zero())});
    }
    if (s.has_translation(j)) {
      if (j == 0) {
        l.root_slot = slot;
      } else {
        l.other_slots.push_back(slot);
      }
      l.slot_joint.push_back(j);
      ++slot;
    }
  }
  return l;
}

}  // namespace mocarc::codec::pga
