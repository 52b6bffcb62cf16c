// Principal geodesic analysis on SO(3)^n (Fletcher, Lu, Joshi 2003), the pose model of Tournier
// et al. 2008, Sec. 2: an intrinsic mean mu per joint, the poses log-mapped at mu into R^{3n},
// PCA there, and poses rebuilt along the leading principal geodesics. docs/math.md has the
// equations. Poses are full frames of local joint rotations, indexed by joint
// (rotations[j], as motion::Clip::frame_rotations(f) gives them); the model reads and writes
// only the entries of its own joints.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <span>
#include <vector>

#include "core/error.h"
#include "math/so3.h"

namespace mocarc::math {

struct PgaModel {
  // The joints the model governs, indices into a frame's rotations; n = joints.size().
  std::vector<int> joints;
  // mu_i: the intrinsic mean of joint joints[i] over the frames, w >= 0.
  std::vector<Eigen::Quaterniond> mean;
  // 3n x K, orthonormal columns v_1..v_K in decreasing variance; rows 3i..3i+2 belong to
  // joints[i]. Each column's entry of largest magnitude is positive (a deterministic sign).
  Eigen::MatrixXd directions;
  // The K variances lambda_j (radians^2) along v_j, descending.
  Eigen::VectorXd variances;
  // The trace of the tangent covariance: the variance over all 3n directions.
  double total_variance = 0.0;

  int joint_count() const { return static_cast<int>(joints.size()); }
  int tangent_dimension() const { return 3 * joint_count(); }
  int component_count() const { return static_cast<int>(directions.cols()); }
  // lambda_j / total_variance for j < component_count(); all zero if the data do not vary.
  Eigen::VectorXd explained_fractions() const;
  // The smallest k whose leading directions explain at least `fraction` of the variance.
  int components_for_fraction(double fraction) const;
};

struct PgaSettings {
  // How many directions to keep; at most min(3n, frames). Negative: as many as that allows.
  int max_components = -1;
  KarcherSettings mean;
};

// Builds the model of `frame_count` frames of `rotations` (frame-major, rotations[f * stride + j],
// stride >= every joint index + 1) over `joints` (distinct, ascending or not). Per joint: the
// Karcher mean; then x_f = [log(mu_i^-1 q_{f,joints[i]})]_i in R^{3n}; the covariance
// C = (1/F) sum_f x_f x_f^T (uncentred: x has mean zero at the intrinsic mean); its eigenvectors.
// Uses the 3n x 3n SelfAdjointEigenSolver, or the thin SVD of the F x 3n data when F < 3n.
// Fails on no frames, bad joint indices or non-finite rotations.
Result<PgaModel> build_pga(const Eigen::Quaterniond* rotations, std::size_t frame_count, int stride,
                           std::span<const int> joints, const PgaSettings& settings = {});

// x = [log(mu_i^-1 q_{joints[i]})]_i, the pose in the tangent space at mu. x.size() == 3n.
void pga_log_map(const PgaModel& model, const Eigen::Quaterniond* frame_rotations,
                 Eigen::Ref<Eigen::VectorXd> x);

// The paper's product form (Sec. 2, p = mu . prod_{j<=k} exp(t_j v_j)), per joint i:
//   q_i = mu_i * exp(t_1 v_1[i]) * exp(t_2 v_2[i]) * ... * exp(t_k v_k[i]),
// v_j[i] = rows 3i..3i+2 of v_j. Writes frame_rotations[joints[i]] only. t.size() == k.
void pga_reconstruct(const PgaModel& model, Eigen::Ref<const Eigen::VectorXd> t,
                     Eigen::Quaterniond* frame_rotations);
// The linearised form q_i = mu_i * exp(sum_j t_j v_j[i]): one exp per joint; equal to the
// product form to first order in t (they differ by commutators of the v_j[i]).
void pga_reconstruct_linear(const PgaModel& model, Eigen::Ref<const Eigen::VectorXd> t,
                            Eigen::Quaterniond* frame_rotations);

// First-order projection t_j = <x, v_j>, j < k = t.size(), x the log map of the pose at mu. Exact
// for the linearised form on in-model poses. Allocates nothing.
void pga_project(const PgaModel& model, const Eigen::Quaterniond* frame_rotations,
                 Eigen::Ref<Eigen::VectorXd> t);

struct PgaRefineSettings {
  int max_iterations = 10;
  double step_tolerance = 1e-12;  // stop when |delta t| is below this
};

// Scratch for pga_project_refined; sized by the first call, reused after (no allocation then).
struct PgaRefineWorkspace {
  Eigen::MatrixXd jacobian;  // 3n x k
  Eigen::VectorXd residual;  // 3n
  Eigen::MatrixXd normal;    // k x k
  Eigen::VectorXd gradient;  // k
  Eigen::VectorXd trial;     // k
};

// Gauss-Newton on E(t) = sum_i |log(p_i(t)^-1 q_i)|^2, p(t) the product form, from the first-order
// projection. The Jacobian of r_i = log(p_i^-1 q_i) is -Jl(r_i)^-1 omega_ij with omega_ij the
// body-frame velocity of p_i along t_j. Returns the number of iterations taken.
int pga_project_refined(const PgaModel& model, const Eigen::Quaterniond* frame_rotations,
                        Eigen::Ref<Eigen::VectorXd> t, PgaRefineWorkspace& workspace,
                        const PgaRefineSettings& settings = {});

}  // namespace mocarc::math
