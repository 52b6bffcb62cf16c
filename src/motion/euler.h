// Euler angles to and from unit quaternions for every Tait-Bryan order and for the 1- and 2-axis
// subsets that BVH channel lists allow. Angles are in radians; the order lists axes as the file
// does, R = R_a0(t0) * R_a1(t1) * R_a2(t2) (intrinsic rotations applied left to right).
#pragma once

#include <Eigen/Geometry>

#include "motion/skeleton.h"

namespace mocarc::motion {

Eigen::Quaterniond euler_to_quaternion(const RotationOrder& order, const double* angles_rad);

// Angles whose composition is `q` (for subsets, the nearest such rotation). When `hint` is
// given, the result is the equivalent angle set closest to it (other branch, 2 pi turns): a
// joint's reference angles (euler_anchor.h), or the frame before's.
void quaternion_to_euler(const RotationOrder& order, const Eigen::Quaterniond& q,
                         double* angles_rad, const double* hint_rad = nullptr);

}  // namespace mocarc::motion
