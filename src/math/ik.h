// Decoding by inverse kinematics in the PGA subspace (Tournier et al. 2008, Sec. 2): find the k
// geodesic coordinates t so that forward kinematics puts target points (end joints) on given
// global positions,
//   minimise E(t) = sum_e |x_e(t) - y_e|^2 + lambda * sum_j t_j^2 / variance_j,
// by Levenberg-Marquardt with the analytic Jacobian. Kinematics come as plain arrays (parent
// indices, local translations), so this module does not depend on motion/. Global transform of
// joint j: G_j = G_parent(j) * [L_j | t_j] (the convention of motion::ForwardKinematics), where
// L_j is the PGA reconstruction for governed joints and the given local rotation otherwise.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <span>
#include <vector>

#include "core/error.h"
#include "math/pga.h"

namespace mocarc::math {

// Which reconstruction of the governed joints the IK inverts (both of pga.h).
enum class PgaForm {
  kProduct,     // q_i = mu_i * prod_j exp(t_j v_j[i]), the paper's; pga_reconstruct
  kLinearised,  // q_i = mu_i * exp(sum_j t_j v_j[i]); pga_reconstruct_linear
};

// A target point: joint `joint`'s frame applied to `offset` (zero: the joint's own origin; an End
// Site's offset: the End Site).
struct IkTarget {
  int joint = 0;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
};

struct IkSettings {
  int max_iterations = 8;         // evaluations of FK + Jacobian after the start
  double prior_weight = 0.0;      // lambda, in squared length units (variances are radians^2)
  double initial_damping = 1e-6;  // Marquardt mu, relative to diag(J^T J + prior)
  double step_tolerance = 1e-10;  // stop when |delta t| is below this
  PgaForm form = PgaForm::kProduct;
  Status validate() const;
};

// One frame's kinematic input. Arrays have one entry per joint of the skeleton.
struct IkFrame {
  // Local rotations of joints the model does not govern; entries of governed joints and of the
  // root are not read.
  const Eigen::Quaterniond* local_rotations = nullptr;
  // Local translations t_j (rest offsets or animated); the root's entry is not read.
  const Eigen::Vector3d* local_translations = nullptr;
  Eigen::Quaterniond root_rotation = Eigen::Quaterniond::Identity();  // global
  Eigen::Vector3d root_position = Eigen::Vector3d::Zero();            // global
  // Target positions y_e, one per IkTarget of the problem; may be null for forward() and
  // jacobian(), which do not read them.
  const Eigen::Vector3d* targets = nullptr;
};

struct IkReport {
  int iterations = 0;             // evaluations after the start
  double initial_cost = 0.0;      // E at the warm start
  double final_cost = 0.0;        // E at the returned t
  double max_target_error = 0.0;  // max_e |x_e(t) - y_e| at the returned t
};

class IkProblem;

// Per-thread scratch for one IkProblem; make it with IkProblem::make_workspace() and reuse it for
// every frame: solve() then allocates nothing.
struct IkWorkspace {
  std::vector<Eigen::Quaterniond> global_rotation;  // per joint
  std::vector<Eigen::Vector3d> global_position;     // per joint (origin)
  std::vector<Eigen::Vector3d> omega;        // world angular velocity of governed slot s along t_l
  std::vector<Eigen::Vector3d> points;       // x_e
  Eigen::VectorXd residual, trial_residual;  // 3m
  Eigen::MatrixXd jacobian, trial_jacobian;  // 3m x k
  Eigen::MatrixXd normal;                    // k x k
  Eigen::VectorXd gradient, step, trial_t;   // k
};

class IkProblem {
 public:
  // parents[j] is joint j's parent, -1 for the root, which must be joint 0; every other parent
  // precedes its child (parents[j] < j). The model's joints are the governed joints (the root may
  // not be one); the first k of its directions are used. Fails with a message on bad input.
  static Result<IkProblem> create(std::span<const int> parents, const PgaModel& model, int k,
                                  std::span<const IkTarget> targets,
                                  const IkSettings& settings = {});

  IkWorkspace make_workspace() const;

  int component_count() const { return k_; }
  int target_count() const { return static_cast<int>(targets_.size()); }
  int joint_count() const { return static_cast<int>(parents_.size()); }
  const IkSettings& settings() const { return settings_; }

  // x_e(t) for every target (points_out has target_count() entries).
  void forward(const IkFrame& frame, Eigen::Ref<const Eigen::VectorXd> t, IkWorkspace& workspace,
               Eigen::Vector3d* points_out) const;
  // dx/dt, 3m x k (rows 3e..3e+2 for target e), analytic.
  void jacobian(const IkFrame& frame, Eigen::Ref<const Eigen::VectorXd> t, IkWorkspace& workspace,
                Eigen::Ref<Eigen::MatrixXd> jacobian_out) const;
  // E(t) of the header comment.
  double cost(const IkFrame& frame, Eigen::Ref<const Eigen::VectorXd> t,
              IkWorkspace& workspace) const;

  // Levenberg-Marquardt from the warm start in t (k entries); writes the solution to t. Fixed
  // iteration cap and a fixed sequence of operations: deterministic. Allocates nothing.
  IkReport solve(const IkFrame& frame, Eigen::Ref<Eigen::VectorXd> t, IkWorkspace& workspace) const;

 private:
  // FK of the active joints at t, target points, residual x - y and, when jacobian != nullptr,
  // the Jacobian. Returns sum |x_e - y_e|^2 (no prior).
  double evaluate(const IkFrame& frame, const Eigen::Ref<const Eigen::VectorXd>& t, IkWorkspace& ws,
                  Eigen::VectorXd& residual, Eigen::MatrixXd* jacobian) const;
  double prior(const Eigen::Ref<const Eigen::VectorXd>& t) const;

  IkSettings settings_;
  int k_ = 0;
  std::vector<int> parents_;
  std::vector<int> slot_of_joint_;          // model slot of a governed joint, -1 otherwise
  std::vector<int> slot_joint_;             // joint of each model slot
  std::vector<Eigen::Quaterniond> mean_;    // per slot
  std::vector<Eigen::Vector3d> direction_;  // v_l[s] at [s * k + l]
  std::vector<double> inverse_variance_;    // per component, floored
  std::vector<IkTarget> targets_;
  std::vector<int> active_joints_;  // ancestors of targets (inclusive), ascending
  // Governed ancestors (inclusive) of target e: chain_slots_[chain_begin_[e] .. chain_begin_[e+1]).
  std::vector<int> chain_begin_;
  std::vector<int> chain_slots_;
};

}  // namespace mocarc::math
