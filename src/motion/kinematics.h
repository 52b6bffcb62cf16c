// Forward kinematics: global positions of every joint and End Site of one frame. Global
// transform of joint j: G_j = G_parent(j) * [R_j | t_j], with t_j the local translation (the rest
// offset, or the animated translation for joints with position channels).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "motion/clip.h"
#include "motion/skeleton.h"

namespace mocarc::motion {

class ForwardKinematics {
 public:
  explicit ForwardKinematics(const Skeleton& skeleton);

  int point_count() const { return point_count_; }

  // Writes point_count() positions: joints in order, then End Sites in joint order. Allocates
  // nothing; uses per-object scratch, so one object serves one thread.
  void positions(const Clip& clip, std::size_t frame, Eigen::Vector3d* out) const;
  // The same from raw arrays (joint_count rotations, one translation per translated joint).
  void positions(const Eigen::Quaterniond* rotations, const Eigen::Vector3d* translations,
                 Eigen::Vector3d* out) const;

  // All frames, frame-major (frame_count x point_count).
  std::vector<Eigen::Vector3d> all_positions(const Clip& clip) const;

  // After positions(): the global rotation of point p's frame (an End Site turns with its joint).
  const Eigen::Quaterniond& point_rotation(int p) const {
    return global_rotation_[p < joint_count() ? p : end_site_joint_[p - joint_count()]];
  }
  int joint_count() const { return static_cast<int>(parent_.size()); }
  // The joint a point belongs to: itself, or the joint of an End Site.
  int point_joint(int p) const {
    return p < joint_count() ? p : end_site_joint_[p - joint_count()];
  }

 private:
  std::vector<int> parent_;
  std::vector<Eigen::Vector3d> offset_;
  std::vector<int> translated_slot_;
  std::vector<int> end_site_joint_;
  std::vector<Eigen::Vector3d> end_site_offset_;
  int point_count_ = 0;
  mutable std::vector<Eigen::Quaterniond> global_rotation_;
};

}  // namespace mocarc::motion
