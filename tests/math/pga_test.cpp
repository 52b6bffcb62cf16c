#include "math/pga.h"

#include <gtest/gtest.h>

#include <Eigen/QR>
#include <random>
#include <vector>

namespace mocarc::math {
namespace {

Eigen::MatrixXd random_orthonormal(int rows, int cols, std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  Eigen::MatrixXd m(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) m(r, c) = normal(rng);
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(m);
  return qr.householderQ() * Eigen::MatrixXd::Identity(rows, cols);
}

Eigen::Quaterniond random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  return Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized();
}

// Frames of a 7-joint skeleton whose joints {1, 2, 3, 5, 6} follow
// q_i = mu_i exp(t_1 v_1[i] + t_2 v_2[i]); joints 0 and 4 are noise the model must not read.
// Frames come in pairs (t, -t), so the per-joint Karcher mean is exactly mu_i.
struct Synthetic {
  static constexpr int kStride = 7;
  std::vector<int> joints{1, 2, 3, 5, 6};
  std::vector<Eigen::Quaterniond> mean;
  Eigen::MatrixXd directions;  // 15 x 2
  std::vector<Eigen::Quaterniond> rotations;
  std::size_t frames = 0;
};

Synthetic make_synthetic(std::size_t pairs, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Synthetic s;
  for (std::size_t i = 0; i < s.joints.size(); ++i) s.mean.push_back(random_rotation(rng));
  s.directions = random_orthonormal(15, 2, rng);
  std::normal_distribution<double> normal;
  s.frames = 2 * pairs;
  s.rotations.resize(s.frames * Synthetic::kStride);
  for (std::size_t p = 0; p < pairs; ++p) {
    const Eigen::Vector2d t(0.5 * normal(rng), 0.2 * normal(rng));
    for (int sign : {1, -1}) {
      Eigen::Quaterniond* frame = s.rotations.data() + (2 * p + (sign < 0)) * Synthetic::kStride;
      for (int j = 0; j < Synthetic::kStride; ++j) frame[j] = random_rotation(rng);
      const Eigen::VectorXd x = sign * (s.directions * t);
      for (std::size_t i = 0; i < s.joints.size(); ++i)
        frame[s.joints[i]] = s.mean[i] * so3_exp(x.segment<3>(3 * i));
    }
  }
  return s;
}

double subspace_gap(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a * a.transpose() - b * b.transpose()).norm();
}

TEST(Pga, RecoversMeanSubspaceAndOrderedVariances) {
  const Synthetic s = make_synthetic(40, 1);
  const Result<PgaModel> built =
      build_pga(s.rotations.data(), s.frames, Synthetic::kStride, s.joints);
  ASSERT_TRUE(built.ok()) << built.error().message;
  const PgaModel& model = *built;
  EXPECT_EQ(model.joints, s.joints);
  ASSERT_EQ(model.joint_count(), 5);
  for (int i = 0; i < 5; ++i) EXPECT_LE(so3_distance(model.mean[i], s.mean[i]), 1e-10);
  ASSERT_EQ(model.component_count(), 15);  // frames >= 3n: all directions
  EXPECT_LE(subspace_gap(model.directions.leftCols(2), s.directions), 1e-8);
  EXPECT_LE(
      (model.directions.transpose() * model.directions - Eigen::MatrixXd::Identity(15, 15)).norm(),
      1e-10);
  for (int j = 1; j < model.component_count(); ++j)
    EXPECT_GE(model.variances[j - 1], model.variances[j]);
  EXPECT_GT(model.variances[1], 1e-3);
  EXPECT_LE(model.variances[2], 1e-14 * model.variances[0]);
  const Eigen::VectorXd fractions = model.explained_fractions();
  EXPECT_NEAR(fractions[0] + fractions[1], 1.0, 1e-12);
  EXPECT_EQ(model.components_for_fraction(0.999999), 2);
  EXPECT_EQ(model.components_for_fraction(0.0), 1);
}

// Both solver paths must give eigenpairs of the tangent covariance the test computes itself.
void expect_eigenpairs_of_covariance(const Synthetic& s, const PgaModel& model) {
  Eigen::MatrixXd covariance = Eigen::MatrixXd::Zero(15, 15);
  Eigen::VectorXd x(15);
  for (std::size_t f = 0; f < s.frames; ++f) {
    pga_log_map(model, s.rotations.data() + f * Synthetic::kStride, x);
    covariance += x * x.transpose();
  }
  covariance /= static_cast<double>(s.frames);
  EXPECT_NEAR(model.total_variance, covariance.trace(), 1e-12);
  for (int j = 0; j < model.component_count(); ++j) {
    const Eigen::VectorXd v = model.directions.col(j);
    EXPECT_LE((covariance * v - model.variances[j] * v).norm(), 1e-10) << j;
    Eigen::Index largest;
    v.cwiseAbs().maxCoeff(&largest);
    EXPECT_GT(v[largest], 0.0);  // the sign convention
  }
}

TEST(Pga, CovarianceAndSvdPathsGiveEigenpairs) {
  const Synthetic many = make_synthetic(40, 2);
  const Result<PgaModel> a = build_pga(many.rotations.data(), many.frames, 7, many.joints);
  ASSERT_TRUE(a.ok());
  expect_eigenpairs_of_covariance(many, *a);
  const Synthetic few = make_synthetic(3, 3);  // 6 frames < 15 dimensions: the SVD path
  const Result<PgaModel> b = build_pga(few.rotations.data(), few.frames, 7, few.joints);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->component_count(), 6);
  expect_eigenpairs_of_covariance(few, *b);
  EXPECT_LE(subspace_gap(b->directions.leftCols(2), few.directions), 1e-8);
  PgaSettings settings;
  settings.max_components = 3;
  const Result<PgaModel> c =
      build_pga(many.rotations.data(), many.frames, 7, many.joints, settings);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->component_count(), 3);
  EXPECT_EQ(c->variances.size(), 3);
}

TEST(Pga, ProjectThenReconstructIsIdentityForInModelPoses) {
  const Synthetic s = make_synthetic(40, 4);
  const Result<PgaModel> model = build_pga(s.rotations.data(), s.frames, 7, s.joints);
  ASSERT_TRUE(model.ok());
  Eigen::VectorXd t(2);
  std::vector<Eigen::Quaterniond> rebuilt(7, Eigen::Quaterniond::Identity());
  for (std::size_t f = 0; f < s.frames; ++f) {
    const Eigen::Quaterniond* frame = s.rotations.data() + f * 7;
    pga_project(*model, frame, t);
    pga_reconstruct_linear(*model, t, rebuilt.data());
    for (int j : s.joints) EXPECT_LE(so3_distance(rebuilt[j], frame[j]), 1e-9) << f << " " << j;
    EXPECT_EQ(rebuilt[0].coeffs(), Eigen::Quaterniond::Identity().coeffs());  // untouched
    EXPECT_EQ(rebuilt[4].coeffs(), Eigen::Quaterniond::Identity().coeffs());
  }
}

TEST(Pga, RefinedProjectionInvertsTheProductForm) {
  const Synthetic s = make_synthetic(40, 5);
  const Result<PgaModel> model = build_pga(s.rotations.data(), s.frames, 7, s.joints);
  ASSERT_TRUE(model.ok());
  std::mt19937_64 rng(6);
  std::normal_distribution<double> normal;
  PgaRefineWorkspace workspace;
  std::vector<Eigen::Quaterniond> pose(7, Eigen::Quaterniond::Identity());
  std::vector<Eigen::Quaterniond> rebuilt(7, Eigen::Quaterniond::Identity());
  for (int trial = 0; trial < 10; ++trial) {
    Eigen::VectorXd truth(4);
    for (int j = 0; j < 4; ++j) truth[j] = 0.6 * normal(rng);
    pga_reconstruct(*model, truth, pose.data());
    Eigen::VectorXd first(4), refined(4);
    pga_project(*model, pose.data(), first);
    pga_project_refined(*model, pose.data(), refined, workspace);
    EXPECT_LE((refined - truth).norm(), 1e-9) << trial;
    // The product and linearised forms differ at second order, so the first-order projection
    // of a product-form pose is off; refinement must do better.
    EXPECT_LE((refined - truth).norm(), (first - truth).norm());
    pga_reconstruct(*model, refined, rebuilt.data());
    for (int j : s.joints) EXPECT_LE(so3_distance(rebuilt[j], pose[j]), 1e-9);
  }
}

TEST(Pga, ProductAndLinearFormsAgreeToFirstOrder) {
  const Synthetic s = make_synthetic(40, 7);
  const Result<PgaModel> model = build_pga(s.rotations.data(), s.frames, 7, s.joints);
  ASSERT_TRUE(model.ok());
  std::vector<Eigen::Quaterniond> product(7), linear(7);
  const Eigen::Vector3d direction(0.3, -0.5, 0.8);
  double previous_gap = 1.0;
  for (const double scale : {1e-1, 1e-2, 1e-3}) {
    const Eigen::VectorXd t = scale * direction;
    pga_reconstruct(*model, t, product.data());
    pga_reconstruct_linear(*model, t, linear.data());
    double gap = 0.0;
    for (int j : s.joints) gap = std::max(gap, so3_distance(product[j], linear[j]));
    EXPECT_LE(gap, 2.0 * scale * scale);  // second order in t
    EXPECT_LT(gap, previous_gap);
    previous_gap = gap;
  }
  // One component: the forms coincide.
  const Eigen::VectorXd one = Eigen::VectorXd::Constant(1, 0.7);
  pga_reconstruct(*model, one, product.data());
  pga_reconstruct_linear(*model, one, linear.data());
  for (int j : s.joints) EXPECT_LE(so3_distance(product[j], linear[j]), 1e-14);
}

TEST(Pga, RejectsBadInput) {
  const Synthetic s = make_synthetic(4, 8);
  EXPECT_FALSE(build_pga(s.rotations.data(), 0, 7, s.joints).ok());
  const std::vector<int> outside{1, 7};
  const Result<PgaModel> bad = build_pga(s.rotations.data(), s.frames, 7, outside);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("joints[1] = 7"), std::string::npos) << bad.error().message;
  const std::vector<int> twice{2, 2};
  EXPECT_FALSE(build_pga(s.rotations.data(), s.frames, 7, twice).ok());
  std::vector<Eigen::Quaterniond> broken = s.rotations;
  broken[3 * 7 + 2].coeffs().setConstant(std::numeric_limits<double>::quiet_NaN());
  const Result<PgaModel> nan = build_pga(broken.data(), s.frames, 7, s.joints);
  ASSERT_FALSE(nan.ok());
  EXPECT_NE(nan.error().message.find("frame 3 joint 2"), std::string::npos);
}

}  // namespace
}  // namespace mocarc::math
