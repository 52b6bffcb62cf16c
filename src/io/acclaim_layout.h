// The Acclaim layout: how a parsed ASF becomes the archive's skeleton (BVH form) and how each
// joint turns its AMC values into a local rotation and translation. Private to io/.
//
// Layout: joint 0 is "root" (Xposition Yposition Zposition and three rotation channels), then
// one joint per bone, depth-first in :hierarchy order. A bone with rotation dofs gets three
// rotation channels (L = C M C^-1 needs all three axes unless C = I): its dof order reversed
// when it has all three, so that BVH angles equal AMC angles where C = I, else Z Y X. A bone
// with translation dofs gets three position channels; a bone without dofs gets none.
//
// Kinematics. Bone b has the axis rotation C_b (its local frame, in global coordinates) and the
// dof rotation M_b. Acclaim composes, for the bone's world frame W_b,
//   W_b = W_parent * C_parent^-1 * C_b * M_b,      W_root = C_root * M_root,
// and draws the bone from its start (the parent's end) to start + W_b * C_b^-1 * (dir_b * len_b),
// dir_b being given in the global rest frame. With G_b = W_b * C_b^-1 (the rotation relative to
// the global rest pose) this is
//   G_b = G_parent * (C_b * M_b * C_b^-1),   end_b = start_b + G_b * (dir_b * len_b),
// which is exactly the BVH form G_j = G_parent * R_j with rest offsets in the global rest frame:
// joint b sits at the bone's start, its local rotation is L_b = C_b * M_b * C_b^-1, and the
// offset of each child of b is dir_b * len_b (zero for the root's children: they start at the
// root). Translation dofs (tx ty tz) move a bone along its own axes C_b before its rotation,
// so the local translation is dir_parent * len_parent + C_b * t.
#pragma once

#include <Eigen/Geometry>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "io/asf_reader.h"
#include "motion/skeleton.h"

namespace mocarc::io::acclaim {

// The rotation by `angle_rad` about coordinate axis `axis` (0 = X, 1 = Y, 2 = Z).
Eigen::Quaterniond axis_angle(int axis, double angle_rad);

// How one joint turns AMC values into its local rotation and translation.
struct JointPlan {
  int joint = 0;
  std::vector<int> dofs;            // AMC value order
  int first_value = 0;              // index of its first value in one AMC frame
  Eigen::Quaterniond axis;          // C
  Eigen::Quaterniond axis_inverse;  // C^-1
  Eigen::Vector3d rest_offset = Eigen::Vector3d::Zero();
  int translated_slot = -1;  // index in Clip::translated_joints, or -1
  bool is_root = false;
};

struct Layout {
  motion::Skeleton skeleton;
  std::vector<JointPlan> plans;  // joint order; plans[0] is the root
  // AMC name -> index into plans, for the root and every bone with dofs (names point into the
  // ASF text).
  std::unordered_map<std::string_view, int> amc_slot;
  int values_per_frame = 0;
};

// The skeleton is not validated here (the caller checks motion::Skeleton::validate).
Layout build_layout(const AsfSkeleton& asf);

}  // namespace mocarc::io::acclaim
