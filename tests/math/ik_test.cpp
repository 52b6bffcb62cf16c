#include "math/ik.h"

#include <gtest/gtest.h>

#include <Eigen/QR>
#include <random>
#include <vector>

namespace mocarc::math {
namespace {

// A small humanoid: 0 root, 1-3 spine to chest, 4-6 arm to hand, 7-9 leg to foot, 10 head,
// 11-13 the other arm. Parents precede children.
struct Rig {
  std::vector<int> parents{-1, 0, 1, 2, 3, 4, 5, 0, 7, 8, 3, 3, 11, 12};
  std::vector<Eigen::Vector3d> offsets;
  std::vector<Eigen::Quaterniond> local;  // non-governed local rotations
  PgaModel model;
  std::vector<IkTarget> targets;
  Eigen::Quaterniond root_rotation;
  Eigen::Vector3d root_position{1.0, 2.0, -0.5};
};

Rig make_rig(int k, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  Rig rig;
  const int joints = static_cast<int>(rig.parents.size());
  for (int j = 0; j < joints; ++j) {
    rig.offsets.emplace_back(normal(rng), 2.0 + normal(rng), 0.5 * normal(rng));
    rig.local.push_back(so3_exp(0.3 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng))));
  }
  rig.root_rotation = so3_exp({0.2, -0.4, 0.1});
  // Governed: everything but the root and joint 12 (an elbow left to its given rotation).
  for (int j = 1; j < joints; ++j)
    if (j != 12) rig.model.joints.push_back(j);
  const int n = rig.model.joint_count();
  for (int i = 0; i < n; ++i)
    rig.model.mean.push_back(so3_exp(0.4 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng))));
  Eigen::MatrixXd m(3 * n, k);
  for (int r = 0; r < 3 * n; ++r)
    for (int c = 0; c < k; ++c) m(r, c) = normal(rng);
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(m);
  rig.model.directions = qr.householderQ() * Eigen::MatrixXd::Identity(3 * n, k);
  rig.model.variances.resize(k);
  for (int c = 0; c < k; ++c) rig.model.variances[c] = 0.3 / (1 + c);
  rig.model.total_variance = rig.model.variances.sum();
  // Hand, foot and head End Sites, the other hand and an elbow's own origin.
  rig.targets = {{6, {0.0, 1.0, 0.2}},
                 {9, {0.3, -1.0, 0.0}},
                 {10, {0.0, 1.5, 0.0}},
                 {13, {0.2, 0.8, -0.1}},
                 {5, Eigen::Vector3d::Zero()}};
  return rig;
}

// Independent forward kinematics: the model's rotations written into the local array, then the
// textbook recursion.
std::vector<Eigen::Vector3d> reference_targets(const Rig& rig, const Eigen::VectorXd& t,
                                               PgaForm form) {
  std::vector<Eigen::Quaterniond> local = rig.local;
  if (form == PgaForm::kProduct)
    pga_reconstruct(rig.model, t, local.data());
  else
    pga_reconstruct_linear(rig.model, t, local.data());
  const std::size_t joints = rig.parents.size();
  std::vector<Eigen::Quaterniond> rotation(joints);
  std::vector<Eigen::Vector3d> position(joints);
  for (std::size_t j = 0; j < joints; ++j) {
    const int p = rig.parents[j];
    if (p < 0) {
      rotation[j] = rig.root_rotation;
      position[j] = rig.root_position;
    } else {
      position[j] = position[p] + rotation[p] * rig.offsets[j];
      rotation[j] = rotation[p] * local[j];
    }
  }
  std::vector<Eigen::Vector3d> out;
  for (const IkTarget& target : rig.targets)
    out.push_back(position[target.joint] + rotation[target.joint] * target.offset);
  return out;
}

IkFrame frame_of(const Rig& rig, const std::vector<Eigen::Vector3d>& targets) {
  IkFrame frame;
  frame.local_rotations = rig.local.data();
  frame.local_translations = rig.offsets.data();
  frame.root_rotation = rig.root_rotation;
  frame.root_position = rig.root_position;
  frame.targets = targets.data();
  return frame;
}

class IkForms : public ::testing::TestWithParam<PgaForm> {};

TEST_P(IkForms, ForwardMatchesReferenceKinematics) {
  const Rig rig = make_rig(5, 1);
  IkSettings settings;
  settings.form = GetParam();
  const Result<IkProblem> problem =
      IkProblem::create(rig.parents, rig.model, 5, rig.targets, settings);
  ASSERT_TRUE(problem.ok()) << problem.error().message;
  IkWorkspace ws = problem->make_workspace();
  const Eigen::VectorXd t = (Eigen::VectorXd(5) << 0.4, -0.3, 0.7, 0.1, -0.5).finished();
  const std::vector<Eigen::Vector3d> expected = reference_targets(rig, t, GetParam());
  std::vector<Eigen::Vector3d> got(rig.targets.size());
  problem->forward(frame_of(rig, expected), t, ws, got.data());
  for (std::size_t e = 0; e < got.size(); ++e) EXPECT_LE((got[e] - expected[e]).norm(), 1e-12);
  EXPECT_LE(problem->cost(frame_of(rig, expected), t, ws), 1e-24);
}

TEST_P(IkForms, AnalyticJacobianMatchesFiniteDifferences) {
  const Rig rig = make_rig(6, 2);
  IkSettings settings;
  settings.form = GetParam();
  const Result<IkProblem> problem =
      IkProblem::create(rig.parents, rig.model, 6, rig.targets, settings);
  ASSERT_TRUE(problem.ok());
  IkWorkspace ws = problem->make_workspace();
  const std::vector<Eigen::Vector3d> unused(rig.targets.size(), Eigen::Vector3d::Zero());
  const IkFrame frame = frame_of(rig, unused);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal;
  const int m = static_cast<int>(rig.targets.size());
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd t(6);
    for (int j = 0; j < 6; ++j) t[j] = 0.5 * normal(rng);
    Eigen::MatrixXd analytic(3 * m, 6);
    problem->jacobian(frame, t, ws, analytic);
    Eigen::MatrixXd numeric(3 * m, 6);
    std::vector<Eigen::Vector3d> plus(m), minus(m);
    const double h = 1e-6;
    for (int j = 0; j < 6; ++j) {
      Eigen::VectorXd tp = t, tm = t;
      tp[j] += h;
      tm[j] -= h;
      problem->forward(frame, tp, ws, plus.data());
      problem->forward(frame, tm, ws, minus.data());
      for (int e = 0; e < m; ++e) numeric.block<3, 1>(3 * e, j) = (plus[e] - minus[e]) / (2 * h);
    }
    EXPECT_LE((analytic - numeric).cwiseAbs().maxCoeff(), 1e-7 * (1.0 + analytic.norm()))
        << "trial " << trial << "\n"
        << analytic - numeric;
    // The elbow target (joint 5's origin) does not move with joint 5's own rotation but does with
    // its ancestors': a non-zero row block.
    EXPECT_GT(analytic.middleRows<3>(3 * 4).norm(), 1e-3);
  }
}

TEST_P(IkForms, RecoversTFromEndJointPositions) {
  const int k = 5;
  const Rig rig = make_rig(k, 4);
  IkSettings settings;
  settings.form = GetParam();
  settings.max_iterations = 30;
  settings.step_tolerance = 1e-14;
  const Result<IkProblem> problem =
      IkProblem::create(rig.parents, rig.model, k, rig.targets, settings);
  ASSERT_TRUE(problem.ok());
  IkWorkspace ws = problem->make_workspace();
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd truth(k);
    for (int j = 0; j < k; ++j) truth[j] = 0.4 * normal(rng);
    const std::vector<Eigen::Vector3d> targets = reference_targets(rig, truth, GetParam());
    // Warm start: a perturbed guess, as the previous frame would give.
    Eigen::VectorXd t = truth;
    for (int j = 0; j < k; ++j) t[j] += 0.15 * normal(rng);
    const IkReport report = problem->solve(frame_of(rig, targets), t, ws);
    EXPECT_LE((t - truth).cwiseAbs().maxCoeff(), 1e-6) << "trial " << trial;
    EXPECT_LE(report.max_target_error, 1e-8);
    EXPECT_LE(report.final_cost, report.initial_cost);
    EXPECT_LE(report.iterations, settings.max_iterations);
  }
}

INSTANTIATE_TEST_SUITE_P(Forms, IkForms,
                         ::testing::Values(PgaForm::kProduct, PgaForm::kLinearised));

TEST(Ik, FewIterationsFromAWarmStartAndDeterminism) {
  const Rig rig = make_rig(4, 6);
  IkSettings settings;  // the default cap
  const Result<IkProblem> problem =
      IkProblem::create(rig.parents, rig.model, 4, rig.targets, settings);
  ASSERT_TRUE(problem.ok());
  IkWorkspace ws = problem->make_workspace();
  const Eigen::VectorXd truth = (Eigen::VectorXd(4) << 0.3, -0.2, 0.25, 0.1).finished();
  const std::vector<Eigen::Vector3d> targets = reference_targets(rig, truth, PgaForm::kProduct);
  Eigen::VectorXd a = truth + Eigen::VectorXd::Constant(4, 0.02);
  Eigen::VectorXd b = a;
  problem->solve(frame_of(rig, targets), a, ws);
  IkWorkspace other = problem->make_workspace();
  problem->solve(frame_of(rig, targets), b, other);
  EXPECT_EQ(a, b);  // bit for bit
  EXPECT_LE((a - truth).norm(), 1e-9);
}

TEST(Ik, PriorPullsTowardsTheMean) {
  const Rig rig = make_rig(4, 7);
  IkSettings free_settings;
  free_settings.max_iterations = 30;
  IkSettings prior_settings = free_settings;
  prior_settings.prior_weight = 5.0;
  const auto free_problem =
      IkProblem::create(rig.parents, rig.model, 4, rig.targets, free_settings);
  const auto prior_problem =
      IkProblem::create(rig.parents, rig.model, 4, rig.targets, prior_settings);
  ASSERT_TRUE(free_problem.ok() && prior_problem.ok());
  IkWorkspace ws = free_problem->make_workspace();
  const Eigen::VectorXd truth = (Eigen::VectorXd(4) << 0.5, -0.4, 0.3, 0.3).finished();
  const std::vector<Eigen::Vector3d> targets = reference_targets(rig, truth, PgaForm::kProduct);
  Eigen::VectorXd t_free = Eigen::VectorXd::Zero(4), t_prior = Eigen::VectorXd::Zero(4);
  free_problem->solve(frame_of(rig, targets), t_free, ws);
  const IkReport report = prior_problem->solve(frame_of(rig, targets), t_prior, ws);
  EXPECT_LE((t_free - truth).norm(), 1e-6);
  // Weighted by 1/variance, the prior shrinks t; the solution beats the truth on the full cost.
  Eigen::VectorXd scaled_free = t_free.cwiseQuotient(rig.model.variances.head(4).cwiseSqrt());
  Eigen::VectorXd scaled_prior = t_prior.cwiseQuotient(rig.model.variances.head(4).cwiseSqrt());
  EXPECT_LT(scaled_prior.norm(), scaled_free.norm());
  EXPECT_LT(report.final_cost, prior_problem->cost(frame_of(rig, targets), truth, ws));
  EXPECT_GT(report.max_target_error, 1e-4);
}

TEST(Ik, RejectsBadKinematics) {
  const Rig rig = make_rig(3, 8);
  std::vector<int> parents = rig.parents;
  parents[5] = 9;  // a child before its parent
  EXPECT_FALSE(IkProblem::create(parents, rig.model, 3, rig.targets).ok());
  EXPECT_FALSE(IkProblem::create(rig.parents, rig.model, 4, rig.targets).ok());  // k too large
  std::vector<IkTarget> targets = rig.targets;
  targets.push_back({99, Eigen::Vector3d::Zero()});
  const auto outside = IkProblem::create(rig.parents, rig.model, 3, targets);
  ASSERT_FALSE(outside.ok());
  EXPECT_NE(outside.error().message.find("target 5"), std::string::npos);
  PgaModel with_root = rig.model;
  with_root.joints[0] = 0;
  EXPECT_FALSE(IkProblem::create(rig.parents, with_root, 3, rig.targets).ok());
  IkSettings bad;
  bad.prior_weight = -1.0;
  EXPECT_FALSE(IkProblem::create(rig.parents, rig.model, 3, rig.targets, bad).ok());
}

}  // namespace
}  // namespace mocarc::math
