#include "io/acclaim_layout.h"

#include <string>
#include <utility>

namespace mocarc::io::acclaim {

using Eigen::Quaterniond;
using Eigen::Vector3d;
using motion::ChannelType;

Quaterniond axis_angle(int axis, double angle_rad) {
  return Quaterniond(Eigen::AngleAxisd(angle_rad, Vector3d::Unit(axis)));
}

namespace {

// R = R_axes[2] * R_axes[1] * R_axes[0], each R_a the rotation by angles_rad[a] (slot per axis).
Quaterniond compose_axis_rotation(const AxisOrder& order, const double angles_rad[3]) {
  Quaterniond r = Quaterniond::Identity();
  for (int a : order.axes) r = axis_angle(a, angles_rad[a]) * r;
  return r;
}

// BVH rotation channels whose product R = R_c0 * R_c1 * R_c2 is the dof rotation when the bone
// has all three rotation dofs (the dof order reversed, since the first dof applies first), and
// Z Y X otherwise: L = C * M * C^-1 needs all three axes whenever C is not the identity.
void add_rotation_channels(const std::vector<int>& dofs, std::vector<ChannelType>& channels) {
  std::vector<int> rotations;
  for (int d : dofs) {
    if (dof_is_rotation(d)) rotations.push_back(d);
  }
  if (rotations.size() != 3) rotations = {kRx, kRy, kRz};
  for (auto it = rotations.rbegin(); it != rotations.rend(); ++it) {
    channels.push_back(static_cast<ChannelType>(*it));
  }
}

}  // namespace

Layout build_layout(const AsfSkeleton& asf) {
  Layout layout;
  std::vector<motion::Joint>& joints = layout.skeleton.joints;
  const double unit = asf.radians_per_unit;

  motion::Joint root;
  root.name = "root";
  root.offset = asf.root.position;
  root.channels = {ChannelType::kXposition, ChannelType::kYposition, ChannelType::kZposition};
  add_rotation_channels(asf.root.order, root.channels);
  joints.push_back(root);
  JointPlan root_plan;
  root_plan.is_root = true;
  root_plan.dofs = asf.root.order;
  const double orientation_rad[3] = {asf.root.orientation[0] * unit, asf.root.orientation[1] * unit,
                                     asf.root.orientation[2] * unit};
  root_plan.axis = compose_axis_rotation(asf.root.axis, orientation_rad);
  root_plan.axis_inverse = root_plan.axis.conjugate();
  root_plan.rest_offset = asf.root.position;
  layout.plans.push_back(root_plan);
  layout.amc_slot.emplace("root", 0);
  layout.values_per_frame = static_cast<int>(asf.root.order.size());

  // Depth-first, children in hierarchy order; each entry is (bone, parent joint).
  std::vector<std::pair<int, int>> stack;
  for (auto it = asf.root.children.rbegin(); it != asf.root.children.rend(); ++it) {
    stack.emplace_back(*it, 0);
  }
  while (!stack.empty()) {
    const auto [b, parent_joint] = stack.back();
    stack.pop_back();
    const AsfBone& bone = asf.bones[b];
    motion::Joint joint;
    joint.name = std::string(bone.name);
    joint.parent = parent_joint;
    if (bone.parent != kRootParent) {
      const AsfBone& parent = asf.bones[bone.parent];
      joint.offset = parent.direction * parent.length;
    }
    if (bone.has_translation()) {
      joint.channels = {ChannelType::kXposition, ChannelType::kYposition, ChannelType::kZposition};
    }
    if (bone.has_rotation()) add_rotation_channels(bone.dofs, joint.channels);
    if (bone.children.empty()) joint.end_site = Vector3d(bone.direction * bone.length);

    JointPlan plan;
    plan.joint = static_cast<int>(joints.size());
    plan.dofs = bone.dofs;
    plan.first_value = layout.values_per_frame;
    const double angles_rad[3] = {bone.axis_angles[0] * unit, bone.axis_angles[1] * unit,
                                  bone.axis_angles[2] * unit};
    plan.axis = compose_axis_rotation(bone.axis_order, angles_rad);
    plan.axis_inverse = plan.axis.conjugate();
    plan.rest_offset = joint.offset;
    if (!bone.dofs.empty())
      layout.amc_slot.emplace(bone.name, static_cast<int>(layout.plans.size()));
    layout.values_per_frame += static_cast<int>(bone.dofs.size());
    layout.plans.push_back(plan);
    joints.push_back(std::move(joint));

    for (auto it = bone.children.rbegin(); it != bone.children.rend(); ++it) {
      stack.emplace_back(*it, plan.joint);
    }
  }
  const std::vector<int> translated = layout.skeleton.translated_joints();
  for (std::size_t k = 0; k < translated.size(); ++k) {
    layout.plans[translated[k]].translated_slot = static_cast<int>(k);
  }
  return layout;
}

}  // namespace mocarc::io::acclaim
