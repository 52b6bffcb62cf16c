#include "codec/pga/assembler.h"

#include "math/pga.h"
#include "math/so3.h"
#include "motion/euler.h"

namespace mocarc::codec::pga {

Assembler::Assembler(const motion::Skeleton& s, const SkeletonLayout& l, const Params& p)
    : skeleton(s), layout(l), params(p) {
  if (p.variant == PgaVariant::kIk && !layout.governed.empty() && p.k() > 0) {
    math::IkSettings settings;
    settings.max_iterations = 6;
    settings.prior_weight = 1e-6;
    settings.form = math::PgaForm::kProduct;
    auto problem =
        math::IkProblem::create(layout.parents, p.model, p.k(), layout.targets, settings);
    if (problem) ik.emplace(std::move(*problem));
  }
}

void Assembler::base(const BlockSignals& s, std::size_t n, motion::Clip& clip,
                     std::size_t first) const {
  const int joints = skeleton.joint_count();
  std::vector<Eigen::Vector3d> local_t(joints);
  for (int j = 0; j < joints; ++j) local_t[j] = skeleton.joints[j].offset;
  std::vector<Eigen::Quaterniond> local_r(joints, Eigen::Quaterniond::Identity());
  std::optional<math::IkWorkspace> workspace;
  Eigen::VectorXd t = Eigen::VectorXd::Zero(params.k());
  if (ik) workspace.emplace(ik->make_workspace());
  std::vector<Eigen::Vector3d> target_points(layout.targets.size());
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t f = first + i;
    Eigen::Quaterniond* rot = clip.frame_rotations(f);
    Eigen::Vector3d* tr = clip.frame_translations(f);
    for (int j = 0; j < joints; ++j) rot[j] = Eigen::Quaterniond::Identity();
    rot[0] = s.root_rotation[i];
    std::size_t moving = 0;
    for (std::size_t o = 0; o < layout.other_slots.size(); ++o) {
      const int slot = layout.other_slots[o];
      tr[slot] = params.slot_moving[o]
                     ? Eigen::Vector3d(s.translations.block<3, 1>(3 * moving++, i))
                     : params.slot_constant[o];
      local_t[layout.slot_joint[slot]] = tr[slot];
    }
    if (layout.root_slot >= 0) tr[layout.root_slot] = s.root_position.col(i);
    if (params.k() == 0) {
      // No geodesics: the base is the mean pose, and residuals are taken about it.
      for (int i = 0; i < params.model.joint_count(); ++i)
        rot[params.model.joints[i]] = params.model.mean[i];
      continue;
    }
    if (params.variant == PgaVariant::kCoefficients) {
      math::pga_reconstruct_linear(params.model, s.coefficients.col(i), rot);
    } else if (ik) {
      for (std::size_t e = 0; e < target_points.size(); ++e)
        target_points[e] = s.targets.block<3, 1>(3 * e, i);
      math::IkFrame frame;
      frame.local_rotations = local_r.data();
      frame.local_translations = local_t.data();
      frame.root_rotation = s.root_rotation[i];
      frame.root_position = s.root_position.col(i);
      frame.targets = target_points.data();
      ik->solve(frame, t, *workspace);  // warm start: the previous frame's t
      math::pga_reconstruct(params.model, t, rot);
    }
  }
}

void Assembler::add_residuals(const BlockSignals& s, std::size_t n, motion::Clip& clip,
                              std::size_t first) const {
  if (!params.residuals) return;
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Quaterniond* rot = clip.frame_rotations(first + i);
    for (std::size_t g = 0; g < layout.governed.size(); ++g) {
      const int j = layout.governed[g];
      rot[j] = rot[j] * math::so3_exp(s.residuals.block<3, 1>(3 * g, i));
    }
  }
}

void Assembler::project_subsets(std::size_t n, motion::Clip& clip, std::size_t first) const {
  for (int j : layout.subset_joints) {
    const motion::RotationOrder order = skeleton.rotation_order(j);
    for (std::size_t i = 0; i < n; ++i) {
      Eigen::Quaterniond& q = clip.frame_rotations(first + i)[j];
      q = expressible(order, q);
    }
  }
}

Eigen::Quaterniond Assembler::expressible(const motion::RotationOrder& order,
                                          const Eigen::Quaterniond& q) {
  double angles[3];
  motion::quaternion_to_euler(order, q, angles);
  return motion::euler_to_quaternion(order, angles);
}

}  // namespace mocarc::codec::pga
