// ACL's shell metric (its qvv error): a joint's error is the largest displacement of the three
// points at distance s along its local x, y and z axes, so that a rotation error shows even where
// no child bone is long (fingers, toes, the head, twist bones). With s = 0 the three points are
// the joint itself. The meter and the probe both measure with these, so they agree to the bit.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace mocarc::motion {

// The three shell points of a frame at `position` turned by `rotation`.
inline void shell_points(const Eigen::Vector3d& position, const Eigen::Quaterniond& rotation,
                         double s, Eigen::Vector3d* out) {
  const Eigen::Matrix3d m = rotation.toRotationMatrix();
  for (int k = 0; k < 3; ++k) out[k] = position + s * m.col(k);
}

// The largest distance of those points from `original` (three points, as shell_points gives).
inline double shell_error(const Eigen::Vector3d* original, const Eigen::Vector3d& position,
                          const Eigen::Quaterniond& rotation, double s) {
  Eigen::Vector3d p[3];
  shell_points(position, rotation, s, p);
  double worst = 0.0;
  for (int k = 0; k < 3; ++k) worst = std::max(worst, (original[k] - p[k]).squaredNorm());
  return std::sqrt(worst);
}

}  // namespace mocarc::motion
