#include "motion/euler.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace mocarc::motion {

namespace {

constexpr double kPi = std::numbers::pi;
// Below this cos b (b within 0.06 degrees of +-90), the third Tait-Bryan angle is taken from the
// residual rotation rather than the matrix.
constexpr double kClosedFormCosB = 1e-3;

Eigen::Quaterniond axis_rotation(int axis, double angle) {
  const double h = 0.5 * angle;
  Eigen::Quaterniond q(std::cos(h), 0.0, 0.0, 0.0);
  q.coeffs()[axis] = std::sin(h);  // coeffs() is (x, y, z, w)
  return q;
}

// The angle about `axis` of a rotation that is (up to rounding) a pure rotation about it.
// In [-pi, pi]: q and -q are the same rotation, so take the one with w >= 0.
double twist_angle(const Eigen::Quaterniond& q, int axis) {
  const double sign = q.w() < 0.0 ? -1.0 : 1.0;
  return 2.0 * std::atan2(sign * q.coeffs()[axis], sign * q.w());
}

double wrap_near(double angle, double hint) {
  const double turns = (hint - angle) / (2.0 * kPi);
  // Within half a turn (nearly always: hints are the frame before) round() is a signed zero,
  // which this adds without the call; the same double either way.
  if (std::abs(turns) < 0.5) return angle + std::copysign(0.0, turns);
  return angle + 2.0 * kPi * std::round(turns);
}

// Tait-Bryan decomposition R = R_i(a) R_j(b) R_k(c) for distinct axes i, j, k.
void decompose_three(int i, int j, int k, const Eigen::Quaterniond& q, double out[3]) {
  const Eigen::Matrix3d m = q.toRotationMatrix();
  // Parity of (i, j, k): +1 for cyclic orders (XYZ, YZX, ZXY), -1 otherwise.
  const double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
  const double sin_b = std::clamp(s * m(i, k), -1.0, 1.0);
  const double b = std::asin(sin_b);
  const double cos_b = std::sqrt(std::max(0.0, 1.0 - sin_b * sin_b));
  // At gimbal lock only a + c (or a - c) is defined: take a = 0 and let c absorb the rest.
  const double a = cos_b > 1e-10 ? std::atan2(-s * m(j, k), m(k, k)) : 0.0;
  out[0] = a;
  out[1] = b;
  // c = atan2(-s m(i, j), m(i, i)), both terms scaled by cos b: their rounding costs about
  // 1e-16 / cos b radians, 1e-13 at the threshold. Nearer the lock, c comes from the residual
  // rotation, which stays accurate there but costs two sincos and an atan2 more.
  if (cos_b > kClosedFormCosB) {
    out[2] = std::atan2(-s * m(i, j), m(i, i));
    return;
  }
  const Eigen::Quaterniond residual = (axis_rotation(i, a) * axis_rotation(j, b)).conjugate() * q;
  out[2] = twist_angle(residual, k);
}

}  // namespace

Eigen::Quaterniond euler_to_quaternion(const RotationOrder& order, const double* angles_rad) {
  // This runs for every joint of every frame a reader reads, so it multiplies by each axis
  // factor (c, s e_k) in closed form: (w, v) (c, s e_k) = (w c - s v_k, c v + s (w e_k + v x e_k)).
  // Zero angles (CMU rows hold many) are identity factors and are skipped.
  double w = 1.0, v[3] = {0.0, 0.0, 0.0};
  for (int i = 0; i < order.count; ++i) {
    if (angles_rad[i] == 0.0) continue;
    const double h = 0.5 * angles_rad[i];
    const double c = std::cos(h), s = std::sin(h);
    const int k = order.axes[i], k1 = (k + 1) % 3, k2 = (k + 2) % 3;
    // v x e_k has v[k2] at k1 and -v[k1] at k2.
    const double nw = w * c - s * v[k];
    const double nk = v[k] * c + s * w;
    const double n1 = v[k1] * c + s * v[k2];
    const double n2 = v[k2] * c - s * v[k1];
    w = nw;
    v[k] = nk;
    v[k1] = n1;
    v[k2] = n2;
  }
  return Eigen::Quaterniond(w, v[0], v[1], v[2]);
}

void quaternion_to_euler(const RotationOrder& order, const Eigen::Quaterniond& q_in,
                         double* angles_rad, const double* hint_rad) {
  const Eigen::Quaterniond q = q_in.normalized();
  if (order.count == 0) return;
  if (order.count == 1) {
    angles_rad[0] = twist_angle(q, order.axes[0]);
    if (hint_rad) angles_rad[0] = wrap_near(angles_rad[0], hint_rad[0]);
    return;
  }
  const int i = order.axes[0], j = order.axes[1];
  const int k = order.count == 3 ? order.axes[2] : 3 - i - j;
  double angles[3];
  decompose_three(i, j, k, q, angles);
  if (order.count == 2) {
    // A rotation R_i(a) R_j(b) with |b| > 90 degrees decomposes canonically as
    // (a - pi, pi - b, pi): move to the branch where the third angle is near zero, then drop it.
    if (std::abs(angles[2]) > kPi / 2) {
      angles[0] += kPi;
      angles[1] = kPi - angles[1];
    }
    for (int s = 0; s < 2; ++s)
      angles_rad[s] = hint_rad ? wrap_near(angles[s], hint_rad[s]) : angles[s];
    return;
  }
  if (!hint_rad) {
    for (int s = 0; s < 3; ++s) angles_rad[s] = angles[s];
    return;
  }
  // The same rotation also has the angles (a + pi, pi - b, c + pi); with 2 pi turns, pick the
  // set nearest the hint (the first on a tie).
  const auto wrapped_cost = [&](const double* candidate, double* wrapped) {
    double cost = 0.0;
    for (int s = 0; s < 3; ++s) {
      wrapped[s] = wrap_near(candidate[s], hint_rad[s]);
      cost += std::abs(wrapped[s] - hint_rad[s]);
    }
    return cost;
  };
  const double cost = wrapped_cost(angles, angles_rad);
  // The other set's first angle is pi from this one's, so it is at least pi - cost from the
  // hint: within pi / 2 (nearly always, the hint being the frame before), this set wins.
  if (cost < kPi / 2) return;
  const double alternative[3] = {angles[0] + kPi, kPi - angles[1], angles[2] + kPi};
  double wrapped[3];
  if (wrapped_cost(alternative, wrapped) < cost) std::copy(wrapped, wrapped + 3, angles_rad);
}

}  // namespace mocarc::motion
