#include "math/ik.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <string>
#include <utility>

namespace mocarc::math {
namespace {

// Solves (A) x = b in place for a symmetric positive definite k x k A, by Cholesky in A's lower
// triangle. Returns false if A is not positive definite. Plain loops: no allocation, fixed order.
bool cholesky_solve(Eigen::MatrixXd& a, Eigen::VectorXd& b) {
  const Eigen::Index k = a.rows();
  for (Eigen::Index j = 0; j < k; ++j) {
    double d = a(j, j);
    for (Eigen::Index p = 0; p < j; ++p) d -= a(j, p) * a(j, p);
    if (!(d > 0.0)) return false;
    const double l = std::sqrt(d);
    a(j, j) = l;
    for (Eigen::Index i = j + 1; i < k; ++i) {
      double s = a(i, j);
      for (Eigen::Index p = 0; p < j; ++p) s -= a(i, p) * a(j, p);
      a(i, j) = s / l;
    }
  }
  for (Eigen::Index i = 0; i < k; ++i) {  // L y = b
    double s = b[i];
    for (Eigen::Index p = 0; p < i; ++p) s -= a(i, p) * b[p];
    b[i] = s / a(i, i);
  }
  for (Eigen::Index i = k - 1; i >= 0; --i) {  // L^T x = y
    double s = b[i];
    for (Eigen::Index p = i + 1; p < k; ++p) s -= a(p, i) * b[p];
    b[i] = s / a(i, i);
  }
  return true;
}

}  // namespace

Status IkSettings::validate() const {
  if (max_iterations < 0) return make_error(ErrorCode::kUsage, "IkSettings: max_iterations < 0");
  if (!(prior_weight >= 0.0) || !std::isfinite(prior_weight))
    return make_error(ErrorCode::kUsage, "IkSettings: prior_weight must be finite and >= 0");
  if (!(initial_damping >= 0.0) || !std::isfinite(initial_damping))
    return make_error(ErrorCode::kUsage, "IkSettings: initial_damping must be finite and >= 0");
  if (!(step_tolerance >= 0.0))
    return make_error(ErrorCode::kUsage, "IkSettings: step_tolerance must be >= 0");
  return Status::success();
}

Result<IkProblem> IkProblem::create(std::span<const int> parents, const PgaModel& model, int k,
                                    std::span<const IkTarget> targets, const IkSettings& settings) {
  MOCARC_RETURN_IF_ERROR(settings.validate());
  const int joint_count = static_cast<int>(parents.size());
  if (joint_count == 0 || parents[0] != -1)
    return make_error(ErrorCode::kInvalidInput, "IkProblem: joint 0 must be the root (parent -1)");
  for (int j = 1; j < joint_count; ++j) {
    if (parents[j] < 0 || parents[j] >= j) {
      return make_error(ErrorCode::kInvalidInput, "IkProblem: joint " + std::to_string(j) +
                                                      " has parent " + std::to_string(parents[j]) +
                                                      "; parents must precede children");
    }
  }
  if (k < 0 || k > model.component_count()) {
    return make_error(ErrorCode::kInvalidInput,
                      "IkProblem: k = " + std::to_string(k) + " but the model has " +
                          std::to_string(model.component_count()) + " directions");
  }
  IkProblem p;
  p.settings_ = settings;
  p.k_ = k;
  p.parents_.assign(parents.begin(), parents.end());
  p.slot_of_joint_.assign(joint_count, -1);
  const int n = model.joint_count();
  for (int s = 0; s < n; ++s) {
    const int j = model.joints[s];
    if (j <= 0 || j >= joint_count) {
      return make_error(
          ErrorCode::kInvalidInput,
          "IkProblem: model joint " + std::to_string(j) +
              (j == 0 ? " is the root, whose rotation is given" : " is outside the skeleton"));
    }
    p.slot_of_joint_[j] = s;
  }
  p.slot_joint_ = model.joints;
  p.mean_ = model.mean;
  p.direction_.resize(static_cast<std::size_t>(n) * k);
  for (int s = 0; s < n; ++s) {
    for (int l = 0; l < k; ++l) p.direction_[s * k + l] = model.directions.block<3, 1>(3 * s, l);
  }
  // 1/variance, floored so a direction of (numerically) zero variance keeps a finite prior.
  const double largest = k > 0 ? std::max(model.variances.head(k).maxCoeff(), 0.0) : 0.0;
  const double floor = std::max(largest * 1e-12, 1e-300);
  p.inverse_variance_.resize(k);
  for (int l = 0; l < k; ++l) p.inverse_variance_[l] = 1.0 / std::max(model.variances[l], floor);

  std::vector<bool> active(joint_count, false);
  p.targets_.assign(targets.begin(), targets.end());
  p.chain_begin_.push_back(0);
  for (std::size_t e = 0; e < targets.size(); ++e) {
    const int joint = targets[e].joint;
    if (joint < 0 || joint >= joint_count) {
      return make_error(ErrorCode::kInvalidInput, "IkProblem: target " + std::to_string(e) +
                                                      " names joint " + std::to_string(joint) +
                                                      ", outside the skeleton");
    }
    for (int a = joint; a >= 0; a = p.parents_[a]) {
      active[a] = true;
      if (p.slot_of_joint_[a] >= 0) p.chain_slots_.push_back(p.slot_of_joint_[a]);
    }
    p.chain_begin_.push_back(static_cast<int>(p.chain_slots_.size()));
  }
  for (int j = 0; j < joint_count; ++j)
    if (active[j]) p.active_joints_.push_back(j);
  return p;
}

IkWorkspace IkProblem::make_workspace() const {
  IkWorkspace ws;
  const int m = target_count();
  ws.global_rotation.assign(joint_count(), Eigen::Quaterniond::Identity());
  ws.global_position.assign(joint_count(), Eigen::Vector3d::Zero());
  ws.omega.assign(slot_joint_.size() * k_, Eigen::Vector3d::Zero());
  ws.points.assign(m, Eigen::Vector3d::Zero());
  ws.residual.setZero(3 * m);
  ws.trial_residual.setZero(3 * m);
  ws.jacobian.setZero(3 * m, k_);
  ws.trial_jacobian.setZero(3 * m, k_);
  ws.normal.setZero(k_, k_);
  ws.gradient.setZero(k_);
  ws.step.setZero(k_);
  ws.trial_t.setZero(k_);
  return ws;
}

double IkProblem::evaluate(const IkFrame& frame, const Eigen::Ref<const Eigen::VectorXd>& t,
                           IkWorkspace& ws, Eigen::VectorXd& residual,
                           Eigen::MatrixXd* jacobian) const {
  assert(t.size() == k_);
  const int k = k_;
  const bool with_jacobian = jacobian != nullptr;
  for (const int j : active_joints_) {
    const int parent = parents_[j];
    if (parent < 0) {
      ws.global_rotation[j] = frame.root_rotation;
      ws.global_position[j] = frame.root_position;
      continue;
    }
    const Eigen::Quaterniond& parent_rotation = ws.global_rotation[parent];
    ws.global_position[j] =
        ws.global_position[parent] + parent_rotation * frame.local_translations[j];
    const int s = slot_of_joint_[j];
    if (s < 0) {
      ws.global_rotation[j] = parent_rotation * frame.local_rotations[j];
      continue;
    }
    const Eigen::Vector3d* w = direction_.data() + static_cast<std::size_t>(s) * k;
    Eigen::Vector3d* omega = ws.omega.data() + static_cast<std::size_t>(s) * k;
    if (settings_.form == PgaForm::kProduct) {
      // Q_l = G_parent mu exp(t_1 w_1) ... exp(t_l w_l); moving t_l turns the joint about the
      // world axis Q_{l-1} w_l (= Q_l w_l, exp(t_l w_l) fixes w_l) at unit rate.
      Eigen::Quaterniond q = parent_rotation * mean_[s];
      for (int l = 0; l < k; ++l) {
        if (with_jacobian) omega[l] = q * w[l];
        q = q * so3_exp(t[l] * w[l]);
      }
      ws.global_rotation[j] = q.normalized();
    } else {
      // L = mu exp(u), u = sum_l t_l w_l; body velocity along t_l is Jr(u) w_l.
      Eigen::Vector3d u = Eigen::Vector3d::Zero();
      for (int l = 0; l < k; ++l) u += t[l] * w[l];
      const Eigen::Quaterniond q = (parent_rotation * mean_[s] * so3_exp(u)).normalized();
      ws.global_rotation[j] = q;
      if (with_jacobian) {
        const Eigen::Matrix3d world_jr = q.toRotationMatrix() * so3_right_jacobian(u);
        for (int l = 0; l < k; ++l) omega[l] = world_jr * w[l];
      }
    }
  }
  double sum = 0.0;
  const int m = target_count();
  for (int e = 0; e < m; ++e) {
    const IkTarget& target = targets_[e];
    const Eigen::Vector3d x =
        ws.global_position[target.joint] + ws.global_rotation[target.joint] * target.offset;
    ws.points[e] = x;
    // forward() needs no targets: then the residual is the point itself.
    const Eigen::Vector3d r = frame.targets != nullptr ? Eigen::Vector3d(x - frame.targets[e]) : x;
    residual.segment<3>(3 * e) = r;
    sum += r.squaredNorm();
    if (!with_jacobian) continue;
    // A turn at rate omega about joint a's origin o_a moves x by omega x (x - o_a).
    auto rows = jacobian->middleRows<3>(3 * e);
    rows.setZero();
    for (int c = chain_begin_[e]; c < chain_begin_[e + 1]; ++c) {
      const int s = chain_slots_[c];
      const Eigen::Vector3d arm = x - ws.global_position[slot_joint_[s]];
      const Eigen::Vector3d* omega = ws.omega.data() + static_cast<std::size_t>(s) * k;
      for (int l = 0; l < k; ++l) rows.col(l) += omega[l].cross(arm);
    }
  }
  return sum;
}

double IkProblem::prior(const Eigen::Ref<const Eigen::VectorXd>& t) const {
  if (settings_.prior_weight == 0.0) return 0.0;
  double sum = 0.0;
  for (int l = 0; l < k_; ++l) sum += t[l] * t[l] * inverse_variance_[l];
  return settings_.prior_weight * sum;
}

void IkProblem::forward(const IkFrame& frame, Eigen::Ref<const Eigen::VectorXd> t, IkWorkspace& ws,
                        Eigen::Vector3d* points_out) const {
  evaluate(frame, t, ws, ws.residual, nullptr);
  std::copy(ws.points.begin(), ws.points.end(), points_out);
}

void IkProblem::jacobian(const IkFrame& frame, Eigen::Ref<const Eigen::VectorXd> t, IkWorkspace& ws,
                         Eigen::Ref<Eigen::MatrixXd> jacobian_out) const {
  evaluate(frame, t, ws, ws.residual, &ws.jacobian);
  jacobian_out = ws.jacobian;
}

double IkProblem::cost(const IkFrame& frame, Eigen::Ref<const Eigen::VectorXd> t,
                       IkWorkspace& ws) const {
  return evaluate(frame, t, ws, ws.residual, nullptr) + prior(t);
}

IkReport IkProblem::solve(const IkFrame& frame, Eigen::Ref<Eigen::VectorXd> t,
                          IkWorkspace& ws) const {
  IkReport report;
  const int k = k_;
  const double lambda = settings_.prior_weight;
  double cost = evaluate(frame, t, ws, ws.residual, &ws.jacobian) + prior(t);
  report.initial_cost = cost;
  double damping = settings_.initial_damping;
  if (k > 0) {
    for (int iteration = 0; iteration < settings_.max_iterations; ++iteration) {
      report.iterations = iteration + 1;
      // Normal equations of the Gauss-Newton model, (J^T J + lambda D) dt = -(J^T r + lambda D t),
      // with Marquardt's damping mu * diag on the left.
      ws.normal.noalias() = ws.jacobian.transpose().lazyProduct(ws.jacobian);
      ws.gradient.noalias() = ws.jacobian.transpose().lazyProduct(ws.residual);
      for (int l = 0; l < k; ++l) {
        ws.normal(l, l) += lambda * inverse_variance_[l];
        ws.gradient[l] += lambda * inverse_variance_[l] * t[l];
      }
      const double scale = ws.normal.diagonal().maxCoeff();
      for (int l = 0; l < k; ++l) {
        ws.normal(l, l) += damping * ws.normal(l, l) + 1e-15 * scale + 1e-300;
      }
      ws.step = -ws.gradient;
      if (!cholesky_solve(ws.normal, ws.step)) break;
      ws.trial_t = t + ws.step;
      const double trial_cost =
          evaluate(frame, ws.trial_t, ws, ws.trial_residual, &ws.trial_jacobian) +
          prior(ws.trial_t);
      if (trial_cost <= cost) {
        t = ws.trial_t;
        cost = trial_cost;
        std::swap(ws.residual, ws.trial_residual);
        std::swap(ws.jacobian, ws.trial_jacobian);
        damping = std::max(damping * (1.0 / 3.0), 1e-12);
        if (ws.step.norm() <= settings_.step_tolerance) break;
      } else {
        damping = std::max(damping * 10.0, 1e-6);
      }
    }
  }
  // ws.points may hold a rejected trial: recompute the errors from the accepted residual.
  report.final_cost = cost;
  double max_error_sq = 0.0;
  for (int e = 0; e < target_count(); ++e)
    max_error_sq = std::max(max_error_sq, ws.residual.segment<3>(3 * e).squaredNorm());
  report.max_target_error = std::sqrt(max_error_sq);
  return report;
}

}  // namespace mocarc::math
