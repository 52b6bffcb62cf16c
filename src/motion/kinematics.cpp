#include "motion/kinematics.h"

namespace mocarc::motion {

ForwardKinematics::ForwardKinematics(const Skeleton& skeleton) {
  const int n = skeleton.joint_count();
  parent_.resize(n);
  offset_.resize(n);
  translated_slot_.assign(n, -1);
  global_rotation_.resize(n);
  int slot = 0;
  for (int j = 0; j < n; ++j) {
    parent_[j] = skeleton.joints[j].parent;
    offset_[j] = skeleton.joints[j].offset;
    if (skeleton.has_translation(j)) translated_slot_[j] = slot++;
    if (skeleton.joints[j].end_site) {
      end_site_joint_.push_back(j);
      end_site_offset_.push_back(*skeleton.joints[j].end_site);
    }
  }
  point_count_ = n + static_cast<int>(end_site_joint_.size());
}

void ForwardKinematics::positions(const Eigen::Quaterniond* rotations,
                                  const Eigen::Vector3d* translations, Eigen::Vector3d* out) const {
  const int n = static_cast<int>(parent_.size());
  for (int j = 0; j < n; ++j) {
    const Eigen::Vector3d& t =
        translated_slot_[j] >= 0 ? translations[translated_slot_[j]] : offset_[j];
    const int p = parent_[j];
    if (p < 0) {
      global_rotation_[j] = rotations[j];
      out[j] = t;
    } else {
      global_rotation_[j] = global_rotation_[p] * rotations[j];
      out[j] = out[p] + global_rotation_[p] * t;
    }
  }
  for (std::size_t e = 0; e < end_site_joint_.size(); ++e) {
    const int j = end_site_joint_[e];
    out[n + e] = out[j] + global_rotation_[j] * end_site_offset_[e];
  }
}

void ForwardKinematics::positions(const Clip& clip, std::size_t frame, Eigen::Vector3d* out) const {
  positions(clip.frame_rotations(frame), clip.frame_translations(frame), out);
}

std::vector<Eigen::Vector3d> ForwardKinematics::all_positions(const Clip& clip) const {
  std::vector<Eigen::Vector3d> out(clip.frame_count * point_count_);
  for (std::size_t f = 0; f < clip.frame_count; ++f)
    positions(clip, f, out.data() + f * point_count_);
  return out;
}

}  // namespace mocarc::motion
