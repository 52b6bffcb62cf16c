#include "math/so3.h"

#include <Eigen/Eigenvalues>
#include <cassert>
#include <cmath>

namespace mocarc::math {

Eigen::Quaterniond so3_exp(const Eigen::Vector3d& rotation_vector) {
  const double theta_sq = rotation_vector.squaredNorm();
  double w;
  double scale;  // sin(theta/2) / theta
  if (theta_sq < 1e-8) {
    // Taylor series of cos(th/2) and sin(th/2)/th to th^4; the next terms are below 1e-20.
    w = 1.0 - theta_sq / 8.0 + theta_sq * theta_sq / 384.0;
    scale = 0.5 - theta_sq / 48.0 + theta_sq * theta_sq / 3840.0;
  } else {
    const double theta = std::sqrt(theta_sq);
    const double half = 0.5 * theta;
    w = std::cos(half);
    scale = std::sin(half) / theta;
  }
  return Eigen::Quaterniond(w, scale * rotation_vector.x(), scale * rotation_vector.y(),
                            scale * rotation_vector.z());
}

Eigen::Vector3d so3_log(const Eigen::Quaterniond& q) {
  // The short way: w >= 0 (q and -q are the same rotation).
  const double sign = q.w() < 0.0 ? -1.0 : 1.0;
  const double w = sign * q.w();
  const Eigen::Vector3d v = sign * q.vec();
  const double s_sq = v.squaredNorm();
  const double n_sq = s_sq + w * w;
  double scale;  // theta / sin(theta/2) for a unit quaternion; theta / |v| in general
  if (s_sq < 1e-16 * n_sq) {
    // theta = 2 atan(s/w) = 2 (s/w - s^3/(3 w^3) + ...): divide by s.
    const double r_sq = s_sq / (w * w);
    scale = 2.0 / w * (1.0 - r_sq / 3.0);
  } else {
    const double s = std::sqrt(s_sq);
    scale = 2.0 * std::atan2(s, w) / s;
  }
  return scale * v;
}

double so3_distance(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  const Eigen::Quaterniond r = a.conjugate() * b;
  return 2.0 * std::atan2(r.vec().norm(), std::abs(r.w()));
}

Eigen::Matrix3d so3_hat(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

Eigen::Matrix3d so3_right_jacobian(const Eigen::Vector3d& v) {
  const double theta_sq = v.squaredNorm();
  double a;  // (1 - cos th) / th^2
  double b;  // (th - sin th) / th^3
  if (theta_sq < 1e-6) {
    a = 0.5 - theta_sq / 24.0 + theta_sq * theta_sq / 720.0;
    b = 1.0 / 6.0 - theta_sq / 120.0 + theta_sq * theta_sq / 5040.0;
  } else {
    const double theta = std::sqrt(theta_sq);
    a = (1.0 - std::cos(theta)) / theta_sq;
    b = (theta - std::sin(theta)) / (theta_sq * theta);
  }
  const Eigen::Matrix3d hat = so3_hat(v);
  return Eigen::Matrix3d::Identity() - a * hat + b * hat * hat;
}

Eigen::Matrix3d so3_right_jacobian_inverse(const Eigen::Vector3d& v) {
  const double theta_sq = v.squaredNorm();
  double c;  // 1/th^2 - (1 + cos th) / (2 th sin th)
  if (theta_sq < 1e-6) {
    c = 1.0 / 12.0 + theta_sq / 720.0 + theta_sq * theta_sq / 30240.0;
  } else {
    const double theta = std::sqrt(theta_sq);
    c = 1.0 / theta_sq - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  }
  const Eigen::Matrix3d hat = so3_hat(v);
  return Eigen::Matrix3d::Identity() + 0.5 * hat + c * hat * hat;
}

Eigen::Quaterniond karcher_mean(std::span<const Eigen::Quaterniond> rotations,
                                std::span<const double> weights, const KarcherSettings& settings,
                                KarcherReport* report) {
  assert(weights.empty() || weights.size() == rotations.size());
  if (report != nullptr) *report = KarcherReport{};
  if (rotations.empty()) return Eigen::Quaterniond::Identity();
  auto weight = [&](std::size_t i) { return weights.empty() ? 1.0 : weights[i]; };

  // Start: the chordal L2 mean, the leading eigenvector of M = sum w q q^T (sign-blind).
  Eigen::Matrix4d moment = Eigen::Matrix4d::Zero();
  double weight_sum = 0.0;
  for (std::size_t i = 0; i < rotations.size(); ++i) {
    const Eigen::Vector4d c = rotations[i].coeffs();
    moment.noalias() += weight(i) * c * c.transpose();
    weight_sum += weight(i);
  }
  assert(weight_sum > 0.0);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eigen(moment);
  Eigen::Vector4d lead = eigen.eigenvectors().col(3);  // eigenvalues ascend
  if (lead.w() < 0.0) lead = -lead;                    // coeffs are (x, y, z, w)
  Eigen::Quaterniond mu(lead.w(), lead.x(), lead.y(), lead.z());
  mu.normalize();

  // Gradient descent on the sum of squared geodesic distances (the Karcher iteration).
  const double inverse_weight_sum = 1.0 / weight_sum;
  int iteration = 0;
  double step_norm = 0.0;
  while (iteration < settings.max_iterations) {
    Eigen::Vector3d step = Eigen::Vector3d::Zero();
    const Eigen::Quaterniond mu_inverse = mu.conjugate();
    for (std::size_t i = 0; i < rotations.size(); ++i) {
      step += weight(i) * so3_log(mu_inverse * rotations[i]);
    }
    step *= inverse_weight_sum;
    step_norm = step.norm();
    ++iteration;
    mu = (mu * so3_exp(step)).normalized();
    if (step_norm <= settings.tolerance_rad) break;
  }
  if (mu.w() < 0.0) mu.coeffs() = -mu.coeffs();
  if (report != nullptr) {
    report->iterations = iteration;
    report->last_step_rad = step_norm;
  }
  return mu;
}

}  // namespace mocarc::math
