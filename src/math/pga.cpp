#include "math/pga.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <string>

namespace mocarc::math {
namespace {

Eigen::Vector3d block_of(const Eigen::MatrixXd& directions, int joint, int column) {
  return directions.block<3, 1>(3 * joint, column);
}

// Flips each column so its entry of largest magnitude (first one on ties) is positive.
void fix_signs(Eigen::MatrixXd& directions) {
  for (Eigen::Index c = 0; c < directions.cols(); ++c) {
    Eigen::Index best = 0;
    directions.col(c).cwiseAbs().maxCoeff(&best);
    if (directions(best, c) < 0.0) directions.col(c) = -directions.col(c);
  }
}

}  // namespace

Eigen::VectorXd PgaModel::explained_fractions() const {
  if (!(total_variance > 0.0)) return Eigen::VectorXd::Zero(variances.size());
  return variances / total_variance;
}

int PgaModel::components_for_fraction(double fraction) const {
  const Eigen::VectorXd f = explained_fractions();
  double sum = 0.0;
  for (Eigen::Index k = 0; k < f.size(); ++k) {
    sum += f[k];
    if (sum >= fraction) return static_cast<int>(k + 1);
  }
  return static_cast<int>(f.size());
}

Result<PgaModel> build_pga(const Eigen::Quaterniond* rotations, std::size_t frame_count, int stride,
                           std::span<const int> joints, const PgaSettings& settings) {
  if (frame_count == 0) return make_error(ErrorCode::kInvalidInput, "build_pga: no frames");
  if (joints.empty()) return make_error(ErrorCode::kInvalidInput, "build_pga: no joints");
  std::vector<bool> seen(static_cast<std::size_t>(std::max(stride, 0)), false);
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const int j = joints[i];
    if (j < 0 || j >= stride) {
      return make_error(ErrorCode::kInvalidInput,
                        "build_pga: joints[" + std::to_string(i) + "] = " + std::to_string(j) +
                            " is outside [0, " + std::to_string(stride) + ")");
    }
    if (seen[j]) {
      return make_error(ErrorCode::kInvalidInput,
                        "build_pga: joint " + std::to_string(j) + " is listed twice");
    }
    seen[j] = true;
  }
  const int n = static_cast<int>(joints.size());
  for (std::size_t f = 0; f < frame_count; ++f) {
    for (int i = 0; i < n; ++i) {
      const Eigen::Quaterniond& q = rotations[f * stride + joints[i]];
      if (!q.coeffs().allFinite() || q.coeffs().squaredNorm() < 0.25) {
        return make_error(ErrorCode::kInvalidInput, "build_pga: frame " + std::to_string(f) +
                                                        " joint " + std::to_string(joints[i]) +
                                                        ": rotation is not a unit quaternion");
      }
    }
  }

  PgaModel model;
  model.joints.assign(joints.begin(), joints.end());
  model.mean.resize(n);
  std::vector<Eigen::Quaterniond> column(frame_count);
  for (int i = 0; i < n; ++i) {
    for (std::size_t f = 0; f < frame_count; ++f) column[f] = rotations[f * stride + joints[i]];
    model.mean[i] = karcher_mean(column, {}, settings.mean);
  }

  // Tangent data, F x 3n, rows x_f^T.
  const int dimension = 3 * n;
  const Eigen::Index frames = static_cast<Eigen::Index>(frame_count);
  Eigen::MatrixXd data(frames, dimension);
  for (Eigen::Index f = 0; f < frames; ++f) {
    for (int i = 0; i < n; ++i) {
      data.block<1, 3>(f, 3 * i) =
          so3_log_at(model.mean[i], rotations[f * stride + joints[i]]).transpose();
    }
  }
  const double inverse_frames = 1.0 / static_cast<double>(frames);
  model.total_variance = data.squaredNorm() * inverse_frames;

  const int rank_cap = static_cast<int>(std::min<Eigen::Index>(dimension, frames));
  const int keep =
      settings.max_components < 0 ? rank_cap : std::min(settings.max_components, rank_cap);
  if (frames >= dimension) {
    const Eigen::MatrixXd covariance = (data.transpose() * data) * inverse_frames;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(covariance);
    // Eigenvalues ascend: take the last `keep` columns, reversed.
    model.directions.resize(dimension, keep);
    model.variances.resize(keep);
    for (int c = 0; c < keep; ++c) {
      model.directions.col(c) = eigen.eigenvectors().col(dimension - 1 - c);
      model.variances[c] = std::max(0.0, eigen.eigenvalues()[dimension - 1 - c]);
    }
  } else {
    // Fewer frames than dimensions: the right singular vectors of the data (singular values
    // descend), variance sigma^2 / F.
    const Eigen::BDCSVD<Eigen::MatrixXd> svd(data, Eigen::ComputeThinV);
    model.directions = svd.matrixV().leftCols(keep);
    model.variances = svd.singularValues().head(keep).array().square() * inverse_frames;
  }
  fix_signs(model.directions);
  return model;
}

void pga_log_map(const PgaModel& model, const Eigen::Quaterniond* frame_rotations,
                 Eigen::Ref<Eigen::VectorXd> x) {
  assert(x.size() == model.tangent_dimension());
  for (int i = 0; i < model.joint_count(); ++i) {
    x.segment<3>(3 * i) = so3_log_at(model.mean[i], frame_rotations[model.joints[i]]);
  }
}

void pga_reconstruct(const PgaModel& model, Eigen::Ref<const Eigen::VectorXd> t,
                     Eigen::Quaterniond* frame_rotations) {
  const int k = static_cast<int>(t.size());
  assert(k <= model.component_count());
  for (int i = 0; i < model.joint_count(); ++i) {
    Eigen::Quaterniond q = model.mean[i];
    for (int j = 0; j < k; ++j) q = q * so3_exp(t[j] * block_of(model.directions, i, j));
    frame_rotations[model.joints[i]] = q.normalized();
  }
}

void pga_reconstruct_linear(const PgaModel& model, Eigen::Ref<const Eigen::VectorXd> t,
                            Eigen::Quaterniond* frame_rotations) {
  const int k = static_cast<int>(t.size());
  assert(k <= model.component_count());
  const Eigen::Index rows = model.directions.rows();
  const double* directions = model.directions.data();  // column-major: component j at j * rows
  for (int i = 0; i < model.joint_count(); ++i) {
    // u = directions.block(3i, 0, 3, k) * t, summed in component order, without the dynamic
    // product's call per joint (this runs for every joint of every frame of every trial).
    Eigen::Vector3d u = Eigen::Vector3d::Zero();
    for (int j = 0; j < k; ++j) {
      u += t[j] * Eigen::Map<const Eigen::Vector3d>(directions + j * rows + 3 * i);
    }
    frame_rotations[model.joints[i]] = (model.mean[i] * so3_exp(u)).normalized();
  }
}

void pga_project(const PgaModel& model, const Eigen::Quaterniond* frame_rotations,
                 Eigen::Ref<Eigen::VectorXd> t) {
  const int k = static_cast<int>(t.size());
  assert(k <= model.component_count());
  t.setZero();
  for (int i = 0; i < model.joint_count(); ++i) {
    const Eigen::Vector3d x = so3_log_at(model.mean[i], frame_rotations[model.joints[i]]);
    t.noalias() += model.directions.block(3 * i, 0, 3, k).transpose() * x;
  }
}

namespace {

// Residuals r_i = log(p_i(t)^-1 q_i) and, if jacobian != nullptr, dr/dt. Returns sum |r_i|^2.
double refine_residual(const PgaModel& model, const Eigen::Quaterniond* frame_rotations,
                       const Eigen::Ref<const Eigen::VectorXd>& t, Eigen::VectorXd& residual,
                       Eigen::MatrixXd* jacobian) {
  const int k = static_cast<int>(t.size());
  double energy = 0.0;
  for (int i = 0; i < model.joint_count(); ++i) {
    // Backward pass: S = E_{j+1} ... E_k; body velocity along t_j is S^-1 v_j[i].
    Eigen::Quaterniond suffix = Eigen::Quaterniond::Identity();
    for (int j = k - 1; j >= 0; --j) {
      const Eigen::Vector3d w = block_of(model.directions, i, j);
      if (jacobian != nullptr) jacobian->block<3, 1>(3 * i, j) = suffix.conjugate() * w;
      suffix = so3_exp(t[j] * w) * suffix;
    }
    const Eigen::Quaterniond p = model.mean[i] * suffix;
    const Eigen::Vector3d r = so3_log(p.conjugate() * frame_rotations[model.joints[i]]);
    residual.segment<3>(3 * i) = r;
    energy += r.squaredNorm();
    if (jacobian != nullptr) {
      // r(p exp(d)) = log(exp(-d) exp(r)) = r - Jl(r)^-1 d, Jl(r)^-1 = Jr(-r)^-1.
      const Eigen::Matrix3d left_inverse = so3_right_jacobian_inverse(-r);
      jacobian->block(3 * i, 0, 3, k) = -left_inverse * jacobian->block(3 * i, 0, 3, k);
    }
  }
  return energy;
}

}  // namespace

int pga_project_refined(const PgaModel& model, const Eigen::Quaterniond* frame_rotations,
                        Eigen::Ref<Eigen::VectorXd> t, PgaRefineWorkspace& ws,
                        const PgaRefineSettings& settings) {
  const int k = static_cast<int>(t.size());
  const int dimension = model.tangent_dimension();
  ws.jacobian.resize(dimension, k);
  ws.residual.resize(dimension);
  ws.normal.resize(k, k);
  ws.gradient.resize(k);
  ws.trial.resize(k);
  pga_project(model, frame_rotations, t);
  if (k == 0) return 0;
  int iteration = 0;
  double energy = refine_residual(model, frame_rotations, t, ws.residual, &ws.jacobian);
  while (iteration < settings.max_iterations) {
    ++iteration;
    ws.normal.noalias() = ws.jacobian.transpose() * ws.jacobian;
    ws.gradient.noalias() = ws.jacobian.transpose() * ws.residual;
    // Solve (J^T J) dt = -J^T r in place; a tiny ridge keeps it definite.
    ws.normal.diagonal().array() += 1e-12 * (1.0 + ws.normal.diagonal().maxCoeff());
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(ws.normal);
    ws.trial = -ws.gradient;
    llt.solveInPlace(ws.trial);
    const double step = ws.trial.norm();
    ws.trial += t;
    const double trial_energy =
        refine_residual(model, frame_rotations, ws.trial, ws.residual, nullptr);
    if (!(trial_energy <= energy)) break;  // no progress: keep t
    t = ws.trial;
    energy = refine_residual(model, frame_rotations, t, ws.residual, &ws.jacobian);
    if (step <= settings.step_tolerance) break;
  }
  return iteration;
}

}  // namespace mocarc::math
