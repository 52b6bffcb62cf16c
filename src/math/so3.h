// SO(3) on unit quaternions: the exponential and logarithm maps, composition, geodesic distance,
// the Jacobians of exp, and the intrinsic (Karcher) mean. Tangent vectors are rotation vectors
// (axis times angle, radians) in the body frame: q * exp(v) turns q by |v| about q's own axis v.
// docs/math.md maps each function to its equation.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <span>

namespace mocarc::math {

// exp: R^3 -> S^3, exp(v) = (cos(|v|/2), sin(|v|/2) v/|v|). Taylor series below |v| = 1e-4, so
// tiny vectors keep full relative precision. Returns a unit quaternion with w >= 0 for |v| <= pi.
Eigen::Quaterniond so3_exp(const Eigen::Vector3d& rotation_vector);

// log: S^3 -> R^3, the inverse of so3_exp. q and -q are the same rotation; the sign with w >= 0 is
// taken, so the result is the short way round, |log(q)| in [0, pi]. q need not be exactly unit
// (atan2 of |vec| and w ignores the scale). Taylor series for tiny angles.
Eigen::Vector3d so3_log(const Eigen::Quaterniond& q);

// a * b: first b, then a (in a's frame). Not renormalised; products of unit quaternions stay unit
// to rounding.
inline Eigen::Quaterniond so3_compose(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a * b;
}
// The inverse of a unit quaternion is its conjugate.
inline Eigen::Quaterniond so3_inverse(const Eigen::Quaterniond& q) { return q.conjugate(); }

// log(base^-1 q): the body-frame tangent vector at `base` that reaches q.
inline Eigen::Vector3d so3_log_at(const Eigen::Quaterniond& base, const Eigen::Quaterniond& q) {
  return so3_log(base.conjugate() * q);
}
// base * exp(v): the point reached from `base` along body-frame tangent v.
inline Eigen::Quaterniond so3_exp_at(const Eigen::Quaterniond& base, const Eigen::Vector3d& v) {
  return base * so3_exp(v);
}

// Geodesic distance |log(a^-1 b)|, radians in [0, pi]; the rotation angle between a and b.
double so3_distance(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

// Right Jacobian of exp: exp(v + dv) = exp(v) * exp(Jr(v) dv) + O(|dv|^2).
//   Jr(v) = I - (1 - cos th)/th^2 [v]x + (th - sin th)/th^3 [v]x^2,  th = |v|.
// The left Jacobian is Jl(v) = Jr(-v) = Jr(v)^T: exp(v + dv) = exp(Jl(v) dv) * exp(v).
Eigen::Matrix3d so3_right_jacobian(const Eigen::Vector3d& v);
// Jr(v)^-1 = I + 1/2 [v]x + (1/th^2 - (1 + cos th)/(2 th sin th)) [v]x^2, for |v| < pi:
// log(exp(v) * exp(d)) = v + Jr(v)^-1 d + O(|d|^2).
Eigen::Matrix3d so3_right_jacobian_inverse(const Eigen::Vector3d& v);

// d/dt exp(t v) = exp(t v) * [v]x: the body-frame angular velocity of t -> exp(t v) is v itself
// (and so is the world-frame one, since exp(t v) leaves v fixed). Here for the record.
inline Eigen::Vector3d so3_exp_line_velocity(const Eigen::Vector3d& v) { return v; }

// [v]x, the cross-product matrix: [v]x w = v x w.
Eigen::Matrix3d so3_hat(const Eigen::Vector3d& v);

struct KarcherSettings {
  int max_iterations = 64;
  // Stops when the update |mean_i log(mu^-1 q_i)| falls below this, radians.
  double tolerance_rad = 1e-13;
};

struct KarcherReport {
  int iterations = 0;
  double last_step_rad = 0.0;  // the norm of the last update; <= tolerance_rad if it converged
};

// The intrinsic mean argmin_mu sum_i w_i d(mu, q_i)^2 (Fletcher et al. 2003, Alg. 1): starting from
// the chordal mean (the leading eigenvector of sum_i w_i q_i q_i^T, which ignores the signs of
// the q_i), iterate mu <- mu * exp(sum_i w_i log(mu^-1 q_i) / sum_i w_i) until the step is below
// tolerance or max_iterations is reached. Deterministic: a fixed sequence of operations.
// `weights` empty means all ones; otherwise one non-negative weight per rotation with a positive
// sum. Returns identity for an empty set. The result has w >= 0.
Eigen::Quaterniond karcher_mean(std::span<const Eigen::Quaterniond> rotations,
                                std::span<const double> weights = {},
                                const KarcherSettings& settings = {},
                                KarcherReport* report = nullptr);

}  // namespace mocarc::math
