// The encoder's first stage (pga/encoder.h): the segment's signals, its model, the bound's
// steps and which translations move.
#include "codec/pga/encoder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "codec/pga/format.h"
#include "codec/step_allocation.h"
#include "math/pga.h"
#include "motion/skeleton.h"

namespace mocarc::codec::pga {

Status Encoder::prepare(double shell_distance) {
  const motion::Clip& clip = source_.clip;
  const motion::Skeleton& skeleton = source_.skeleton;
  const SkeletonLayout& l = source_.layout;
  const std::size_t F = clip.frame_count;
  base_.first_frame = frame_offset_;
  base_.frame_count = static_cast<std::uint32_t>(F);
  base_.frame_time_s = clip.frame_time_s;
  // Blocks of about block_seconds, a power of two frames.
  const double frames_per_block = options_.block_seconds / std::max(clip.frame_time_s, 1e-6);
  const std::uint32_t max_block = options_.max_block_frames;  // validated: 16..kMaxBlockFrames
  std::uint32_t block = 16;
  while (block < max_block && block * 1.5 < frames_per_block) block *= 2;
  base_.block_frames = block;

  source_.meter.emplace(skeleton, clip, shell_distance);
  const motion::ErrorMeter& meter = *source_.meter;

  source_.subtree.assign(skeleton.joint_count(), {});
  for (int d = 0; d < skeleton.joint_count(); ++d) {
    for (int a = d; a >= 0; a = skeleton.joints[a].parent) source_.subtree[a].push_back(d);
  }
  source_.rotation_orders.clear();
  for (int j = 0; j < skeleton.joint_count(); ++j)
    source_.rotation_orders.push_back(skeleton.rotation_order(j));
  source_.governed_index.assign(skeleton.joint_count(), -1);
  for (std::size_t g = 0; g < l.governed.size(); ++g)
    source_.governed_index[l.governed[g]] = static_cast<int>(g);
  source_.root_position.resize(F);
  source_.root_rotation.resize(F);
  for (std::size_t f = 0; f < F; ++f) {
    source_.root_position[f] = meter.position(f, 0);
    source_.root_rotation[f] = clip.frame_rotations(f)[0];
  }
  // End-joint targets.
  source_.targets.resize(3 * l.targets.size(), F);
  {
    std::vector<int> end_site_index(skeleton.joint_count(), -1);
    int next = skeleton.joint_count();
    for (int j = 0; j < skeleton.joint_count(); ++j) {
      if (skeleton.joints[j].end_site) end_site_index[j] = next++;
    }
    for (std::size_t e = 0; e < l.targets.size(); ++e) {
      const int j = l.targets[e].joint;
      const int point = end_site_index[j] >= 0 ? end_site_index[j] : j;
      for (std::size_t f = 0; f < F; ++f)
        source_.targets.block<3, 1>(3 * e, f) = meter.position(f, point);
    }
  }

  // The model, quantised as stored; the coefficients project onto the quantised model.
  const int n = static_cast<int>(l.governed.size());
  if (fixed_model_) {
    set_model(base_, *fixed_model_, l.governed);
  } else if (n > 0 && F > 0) {
    math::PgaSettings settings;
    settings.max_components = std::min<int>({kMaxComponents, 3 * n, static_cast<int>(F)});
    auto model =
        math::build_pga(clip.rotations.data(), F, skeleton.joint_count(), l.governed, settings);
    if (!model) return model.error();
    set_model(base_, quantise(*model), l.governed);
  } else {
    QuantisedPoseModel identity;  // no frames: an identity mean, k = 0
    identity.mean_rotvec.assign(3 * l.governed.size(), 0.0f);
    set_model(base_, std::move(identity), l.governed);
  }
  const int K = base_.k();
  source_.coefficients.resize(K, F);
  if (K > 0) {
    Eigen::VectorXd t(K);
    for (std::size_t f = 0; f < F; ++f) {
      math::pga_project(base_.model, clip.frame_rotations(f), t);
      source_.coefficients.col(f) = t;
    }
  }
  reach_ = rotation_reach(skeleton, clip, shell_distance);
  // Which points each joint's rotation moves: every point whose chain passes below the joint.
  const int joints = skeleton.joint_count();
  std::vector<int> point_joint(meter.point_count());
  for (int j = 0; j < joints; ++j) point_joint[j] = j;
  for (int j = 0, next = joints; j < joints; ++j) {
    if (skeleton.joints[j].end_site) point_joint[next++] = j;
  }
  moment_.assign(joints, 0.0);
  moved_points_.assign(joints, 0);
  const std::size_t stride = std::max<std::size_t>(1, F / 64);  // a sample of frames suffices
  std::size_t sampled = 0;
  for (std::size_t f = 0; f < F; f += stride, ++sampled) {
    for (int p = 0; p < meter.point_count(); ++p) {
      // An End Site moves with its own joint's rotation; a joint only with its ancestors'.
      for (int a = p < joints ? skeleton.joints[p].parent : point_joint[p]; a >= 0;
           a = skeleton.joints[a].parent) {
        moment_[a] += (meter.position(f, p) - meter.position(f, a)).squaredNorm();
        if (f == 0) ++moved_points_[a];
      }
    }
  }
  for (double& m : moment_) m /= std::max<std::size_t>(1, sampled);
  return Status::success();
}

void Encoder::prepare_bound(double tolerance, double shell_distance, bool under_tolerance) {
  tolerance_steps_ = tolerance_steps(source_.skeleton, source_.clip, tolerance, shell_distance);
  // Per joint, the bound's rotation step in tangent form: a rotation vector quantised with
  // step s per component errs by at most sqrt(3) s / 2, as an Euler triple of step s / sqrt(3).
  // A joint whose rotation moves no measured point keeps a fixed step (not scaled).
  const motion::Skeleton& s = source_.skeleton;
  const double to_rad = std::numbers::pi / 180.0;
  rotation_step_.assign(s.joint_count(), std::numeric_limits<double>::infinity());
  rotation_scalable_.assign(s.joint_count(), false);
  min_position_step_ = std::numeric_limits<double>::infinity();
  for (int j = 0, c = 0; j < s.joint_count(); ++j) {
    for (motion::ChannelType type : s.joints[j].channels) {
      if (motion::is_rotation(type)) {
        rotation_step_[j] = std::min(rotation_step_[j], tolerance_steps_.step[c]);
        rotation_scalable_[j] = rotation_scalable_[j] || tolerance_steps_.scalable[c];
      } else {
        min_position_step_ = std::min(min_position_step_, tolerance_steps_.step[c]);
      }
      ++c;
    }
    rotation_step_[j] = std::isfinite(rotation_step_[j])
                            ? rotation_step_[j] * to_rad * std::sqrt(3.0)
                            : kFreeRotationStepDeg * to_rad;
  }
  if (!std::isfinite(min_position_step_)) min_position_step_ = tolerance;
  // Compensation pays only where the tolerance is small against the lever a rotation error has
  // below a joint: the shell distance, or on joint positions the median bone (docs/codec.md,
  // Design decisions: Each joint coded under its decoded parent).
  double lever = shell_distance;
  if (!(lever > 0.0)) {
    std::vector<double> bones;
    for (const motion::Joint& joint : s.joints) {
      if (joint.parent >= 0 && joint.offset.norm() > 0.0) bones.push_back(joint.offset.norm());
    }
    std::nth_element(bones.begin(), bones.begin() + bones.size() / 2, bones.end());
    lever = bones.empty() ? 0.0 : bones[bones.size() / 2];
  }
  tries_compensation_ = options_.compensate_ancestors && under_tolerance &&
                        tolerance <= kCompensatedToleranceShare * lever;
  compensation_suffices_ = tolerance <= kCompensatedOnlyShare * lever;
  if (tries_compensation_ && source_.global_rotations.empty()) {
    source_.global_rotations.resize(source_.clip.rotations.size());
    global_rotations(source_.clip.rotations.data(), source_.clip.frame_count,
                     source_.global_rotations.data());
  }
}

// Non-root translations that do not move (to within a small fraction of what the target allows:
// sources print constants with noise in the last digits) are stored once in the header, or not
// at all when they are the skeleton's offset.
void Encoder::classify_slots(double threshold) {
  const motion::Clip& clip = source_.clip;
  const motion::Skeleton& skeleton = source_.skeleton;
  const SkeletonLayout& l = source_.layout;
  const std::size_t F = clip.frame_count;
  const std::size_t slots = clip.translated_joints.size();
  base_.slot_moving.assign(l.other_slots.size(), 0);
  base_.slot_is_offset.assign(l.other_slots.size(), 0);
  base_.slot_constant.assign(l.other_slots.size(), Eigen::Vector3d::Zero());
  std::vector<int> moving_slots;
  for (std::size_t o = 0; o < l.other_slots.size(); ++o) {
    const int slot = l.other_slots[o];
    const Eigen::Vector3d offset = skeleton.joints[l.slot_joint[slot]].offset;
    Eigen::Vector3d lo = F > 0 ? clip.translations[slot] : offset;
    Eigen::Vector3d hi = lo;
    for (std::size_t f = 1; f < F; ++f) {
      lo = lo.cwiseMin(clip.translations[f * slots + slot]);
      hi = hi.cwiseMax(clip.translations[f * slots + slot]);
    }
    const Eigen::Vector3d middle = 0.5 * (lo + hi);
    const bool constant = (hi - lo).maxCoeff() <= 2.0 * threshold;
    base_.slot_moving[o] = constant ? 0 : 1;
    if (!constant) {
      moving_slots.push_back(slot);
    } else if ((middle - offset).cwiseAbs().maxCoeff() + 0.5 * (hi - lo).maxCoeff() <= threshold) {
      base_.slot_is_offset[o] = 1;
      base_.slot_constant[o] = offset;
    } else {
      base_.slot_constant[o] = middle.cast<float>().cast<double>();
    }
  }
  source_.translations.resize(3 * moving_slots.size(), F);
  for (std::size_t f = 0; f < F; ++f) {
    for (std::size_t m = 0; m < moving_slots.size(); ++m) {
      source_.translations.block<3, 1>(3 * m, f) = clip.translations[f * slots + moving_slots[m]];
    }
  }
}

}  // namespace mocarc::codec::pga
