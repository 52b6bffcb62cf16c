#include "math/so3.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "support/test_support.h"

namespace mocarc::math {
namespace {

constexpr double kPi = std::numbers::pi;

Eigen::Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  Eigen::Vector3d v(normal(rng), normal(rng), normal(rng));
  return v.normalized();
}

Eigen::Quaterniond random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  return Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized();
}

// q and -q are the same rotation: compare up to sign.
double quaternion_gap(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return std::min((a.coeffs() - b.coeffs()).norm(), (a.coeffs() + b.coeffs()).norm());
}

TEST(So3, IdentityMapsToZeroAndBack) {
  EXPECT_EQ(so3_log(Eigen::Quaterniond::Identity()), Eigen::Vector3d::Zero());
  const Eigen::Quaterniond q = so3_exp(Eigen::Vector3d::Zero());
  EXPECT_EQ(q.w(), 1.0);
  EXPECT_EQ(q.vec(), Eigen::Vector3d::Zero());
}

TEST(So3, ExpMatchesAngleAxis) {
  std::mt19937_64 rng(1);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector3d axis = random_unit(rng);
    const double angle = 3.0 * (trial + 0.5) / 100.0;
    const Eigen::Quaterniond expected(Eigen::AngleAxisd(angle, axis));
    EXPECT_LT(quaternion_gap(so3_exp(angle * axis), expected), 1e-15);
  }
}

TEST(So3, NearIdentityKeepsRelativePrecision) {
  std::mt19937_64 rng(2);
  for (const double angle : {1e-300, 1e-20, 1e-12, 1e-9, 1e-6, 1e-4, 1.01e-4, 1e-3}) {
    const Eigen::Vector3d v = angle * random_unit(rng);
    const Eigen::Quaterniond q = so3_exp(v);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    EXPECT_LE((q.vec() - std::sin(0.5 * angle) / angle * v).norm(), 1e-15 * angle) << angle;
    EXPECT_LE((so3_log(q) - v).norm(), 1e-14 * angle) << angle;
  }
}

TEST(So3, NearPiTakesTheShortWay) {
  std::mt19937_64 rng(3);
  for (const double gap : {1e-3, 1e-6, 1e-9, 1e-12}) {
    const Eigen::Vector3d axis = random_unit(rng);
    const Eigen::Vector3d v = (kPi - gap) * axis;
    EXPECT_LE((so3_log(so3_exp(v)) - v).norm(), 1e-12) << gap;
    // Just past pi the short way is the other way round the same axis.
    const Eigen::Vector3d past = (kPi + gap) * axis;
    const Eigen::Quaterniond q = so3_exp(past);
    EXPECT_LT(q.w(), 0.0);
    const Eigen::Vector3d log = so3_log(q);
    EXPECT_LE(log.norm(), kPi);
    EXPECT_LE((log - (-(kPi - gap)) * axis).norm(), 1e-12) << gap;
  }
  // Exactly pi: either axis sign is right, the angle is pi.
  const Eigen::Quaterniond half_turn(0.0, 0.0, 1.0, 0.0);
  EXPECT_NEAR(so3_log(half_turn).norm(), kPi, 1e-15);
  EXPECT_LT(quaternion_gap(so3_exp(so3_log(half_turn)), half_turn), 1e-15);
}

TEST(So3, RandomRoundTrips) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> angle(0.0, kPi);
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Vector3d v = angle(rng) * random_unit(rng);
    EXPECT_LE((so3_log(so3_exp(v)) - v).norm(), 1e-12);
    const Eigen::Quaterniond q = random_rotation(rng);
    const Eigen::Vector3d log = so3_log(q);
    EXPECT_LE(log.norm(), kPi + 1e-15);
    EXPECT_LT(quaternion_gap(so3_exp(log), q), 1e-14);
    // Scale does not matter to log.
    EXPECT_LE((so3_log(Eigen::Quaterniond(2.5 * q.coeffs())) - log).norm(), 1e-13);
  }
}

TEST(So3, ComposeInverseAndDistance) {
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Quaterniond a = random_rotation(rng);
    const Eigen::Quaterniond b = random_rotation(rng);
    EXPECT_LT(quaternion_gap(so3_compose(a, so3_inverse(a)), Eigen::Quaterniond::Identity()),
              1e-15);
    const Eigen::Vector3d x(0.3, -1.0, 2.0);
    EXPECT_LE((so3_compose(a, b) * x - a * (b * x)).norm(), 1e-13);
    const double d = so3_distance(a, b);
    EXPECT_NEAR(d, so3_distance(b, a), 1e-14);
    EXPECT_NEAR(d, test::rotation_distance(a, b), 1e-13);
    EXPECT_NEAR(d, so3_log_at(a, b).norm(), 1e-13);
    EXPECT_LT(quaternion_gap(so3_exp_at(a, so3_log_at(a, b)), b), 1e-14);
    // Left-invariance of the metric.
    const Eigen::Quaterniond g = random_rotation(rng);
    EXPECT_NEAR(so3_distance(g * a, g * b), d, 1e-13);
  }
  EXPECT_NEAR(so3_distance(Eigen::Quaterniond::Identity(), so3_exp({0.0, 0.0, 1e-12})), 1e-12,
              1e-24);
}

TEST(So3, RightJacobianMatchesFiniteDifferences) {
  std::mt19937_64 rng(6);
  for (const double angle : {0.0, 1e-5, 0.3, 1.5, 3.0}) {
    const Eigen::Vector3d v = angle * random_unit(rng);
    const Eigen::Matrix3d jr = so3_right_jacobian(v);
    const double h = 1e-6;
    Eigen::Matrix3d numeric;
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d dv = h * Eigen::Vector3d::Unit(c);
      // exp(v)^-1 exp(v + dv) = exp(Jr dv); central difference.
      numeric.col(c) = (so3_log(so3_exp(v).conjugate() * so3_exp(v + dv)) -
                        so3_log(so3_exp(v).conjugate() * so3_exp(v - dv))) /
                       (2 * h);
    }
    EXPECT_LE((jr - numeric).norm(), 1e-8) << angle;
    EXPECT_LE((jr * so3_right_jacobian_inverse(v) - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_LE((so3_right_jacobian(-v) - jr.transpose()).norm(), 1e-15);  // Jl = Jr^T
  }
}

TEST(So3, ExpLineVelocityIsTheDirection) {
  const Eigen::Vector3d v(0.2, -0.7, 0.4);
  const double t = 0.8;
  const double h = 1e-6;
  const Eigen::Vector3d body = so3_log(so3_exp(t * v).conjugate() * so3_exp((t + h) * v)) / h;
  EXPECT_LE((body - so3_exp_line_velocity(v)).norm(), 1e-9);
}

TEST(KarcherMean, SymmetricSetAveragesToItsCentre) {
  std::mt19937_64 rng(7);
  const Eigen::Quaterniond centre = random_rotation(rng);
  std::vector<Eigen::Quaterniond> set;
  for (int p = 0; p < 6; ++p) {
    const Eigen::Vector3d a = (0.2 + 0.15 * p) * random_unit(rng);
    set.push_back(centre * so3_exp(a));
    set.push_back(centre * so3_exp(-a));
  }
  KarcherReport report;
  const Eigen::Quaterniond mean = karcher_mean(set, {}, {}, &report);
  EXPECT_LE(so3_distance(mean, centre), 1e-12);
  EXPECT_GE(mean.w(), 0.0);
  EXPECT_LE(report.last_step_rad, KarcherSettings{}.tolerance_rad);
  EXPECT_LT(report.iterations, KarcherSettings{}.max_iterations);
  // The chordal start is not the intrinsic mean in general: it took steps.
  EXPECT_GE(report.iterations, 1);
}

TEST(KarcherMean, SingleElementAndEmpty) {
  std::mt19937_64 rng(8);
  const Eigen::Quaterniond q = random_rotation(rng);
  const std::vector<Eigen::Quaterniond> one{q};
  EXPECT_LE(so3_distance(karcher_mean(one), q), 1e-14);
  EXPECT_EQ(karcher_mean({}).w(), 1.0);
}

TEST(KarcherMean, SatisfiesTheStationarityCondition) {
  std::mt19937_64 rng(9);
  const Eigen::Quaterniond centre = random_rotation(rng);
  std::vector<Eigen::Quaterniond> set;
  std::vector<double> weights;
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (int i = 0; i < 40; ++i) {
    Eigen::Quaterniond q = centre * so3_exp(1.2 * uniform(rng) * random_unit(rng));
    if (i % 3 == 0) q.coeffs() = -q.coeffs();  // the sign of a sample must not matter
    set.push_back(q);
    weights.push_back(0.1 + uniform(rng));
  }
  for (const bool weighted : {false, true}) {
    const Eigen::Quaterniond mean = karcher_mean(set, weighted ? weights : std::vector<double>{});
    Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < set.size(); ++i)
      gradient += (weighted ? weights[i] : 1.0) * so3_log_at(mean, set[i]);
    EXPECT_LE(gradient.norm(), 1e-11);
  }
}

TEST(KarcherMean, WeightedPairLiesOnTheGeodesic) {
  const Eigen::Quaterniond a = so3_exp({0.1, 0.2, -0.3});
  const Eigen::Vector3d v(0.5, -0.4, 0.9);
  const std::vector<Eigen::Quaterniond> pair{a, a * so3_exp(v)};
  const std::vector<double> weights{3.0, 1.0};
  EXPECT_LE(so3_distance(karcher_mean(pair, weights), a * so3_exp(0.25 * v)), 1e-12);
}

TEST(KarcherMean, InvariantUnderLeftMultiplication) {
  std::mt19937_64 rng(10);
  std::vector<Eigen::Quaterniond> set;
  for (int i = 0; i < 25; ++i)
    set.push_back(so3_exp(0.8 * random_unit(rng)) * so3_exp({0.4, 0, 0}));
  const Eigen::Quaterniond g = random_rotation(rng);
  std::vector<Eigen::Quaterniond> moved;
  for (const auto& q : set) moved.push_back(g * q);
  EXPECT_LE(so3_distance(karcher_mean(moved), g * karcher_mean(set)), 1e-12);
}

TEST(KarcherMean, IsDeterministic) {
  std::mt19937_64 rng(11);
  std::vector<Eigen::Quaterniond> set;
  for (int i = 0; i < 30; ++i) set.push_back(random_rotation(rng));
  const Eigen::Quaterniond a = karcher_mean(set);
  const Eigen::Quaterniond b = karcher_mean(set);
  EXPECT_EQ(a.coeffs(), b.coeffs());
}

}  // namespace
}  // namespace mocarc::math
