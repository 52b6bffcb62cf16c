#include "motion/euler.h"

#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "support/test_support.h"

namespace mocarc::motion {
namespace {

constexpr double kPi = std::numbers::pi;

RotationOrder order_of(std::initializer_list<int> axes) {
  RotationOrder o;
  for (int a : axes) o.axes[o.count++] = static_cast<std::int8_t>(a);
  return o;
}

std::vector<RotationOrder> all_three_axis_orders() {
  std::vector<RotationOrder> orders;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        if (i != j && j != k && i != k) orders.push_back(order_of({i, j, k}));
  return orders;
}

TEST(Euler, ComposesAxisRotationsInFileOrder) {
  // R = Rz(90) * Rx(90): applied to +Y, Rx takes Y to Z, then Rz leaves Z alone.
  const RotationOrder zx = order_of({2, 0});
  const double angles[2] = {kPi / 2, kPi / 2};
  const Eigen::Vector3d v = euler_to_quaternion(zx, angles) * Eigen::Vector3d::UnitY();
  EXPECT_NEAR((v - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
}

TEST(Euler, RoundTripsEveryOrderAtRandomAngles) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  std::uniform_real_distribution<double> middle(-kPi / 2 + 1e-3, kPi / 2 - 1e-3);
  for (const RotationOrder& order : all_three_axis_orders()) {
    for (int n = 0; n < 500; ++n) {
      const double in[3] = {angle(rng), middle(rng), angle(rng)};
      const Eigen::Quaterniond q = euler_to_quaternion(order, in);
      double out[3];
      quaternion_to_euler(order, q, out);
      for (int s = 0; s < 3; ++s) EXPECT_NEAR(out[s], in[s], 1e-9);
      EXPECT_QUAT_NEAR(euler_to_quaternion(order, out), q, 1e-12);
    }
  }
}

TEST(Euler, RoundTripsAtGimbalLock) {
  for (const RotationOrder& order : all_three_axis_orders()) {
    for (double b : {kPi / 2, -kPi / 2, kPi / 2 - 1e-9}) {
      const double in[3] = {0.3, b, -1.1};
      const Eigen::Quaterniond q = euler_to_quaternion(order, in);
      double out[3];
      quaternion_to_euler(order, q, out);
      EXPECT_QUAT_NEAR(euler_to_quaternion(order, out), q, 1e-8);
    }
  }
}

// The third angle comes from the matrix where cos b > 1e-3 and from the residual rotation
// nearer the lock: both sides of that switch give back the rotation and the angles.
TEST(Euler, RoundTripsOnBothSidesOfTheClosedForm) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  for (const RotationOrder& order : all_three_axis_orders()) {
    for (double cos_b : {0.5, 2e-3, 1.001e-3, 0.999e-3, 5e-4, 1e-5}) {
      for (double sign : {1.0, -1.0}) {
        const double in[3] = {angle(rng), sign * std::acos(cos_b), angle(rng)};
        const Eigen::Quaterniond q = euler_to_quaternion(order, in);
        double out[3];
        quaternion_to_euler(order, q, out);
        // b itself (asin near 1) loses about 1e-16 / cos b on either side.
        EXPECT_QUAT_NEAR(euler_to_quaternion(order, out), q, 1e-12 + 1e-15 / cos_b);
        if (cos_b > 1e-4) {
          for (int s = 0; s < 3; ++s) EXPECT_NEAR(out[s], in[s], 1e-9) << cos_b;
        }
      }
    }
  }
}

TEST(Euler, HintPicksTheContinuousBranch) {
  const RotationOrder zyx = order_of({2, 1, 0});
  // Angles beyond +-180 and a middle angle beyond 90, as real files hold after unwrapping.
  const double in[3] = {3.5, 2.0, -4.0};
  const Eigen::Quaterniond q = euler_to_quaternion(zyx, in);
  const double hint[3] = {3.45, 2.05, -3.9};
  double out[3];
  quaternion_to_euler(zyx, q, out, hint);
  for (int s = 0; s < 3; ++s) EXPECT_NEAR(out[s], in[s], 1e-9);
}

TEST(Euler, SubsetsRoundTrip) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> angle(-3.0, 3.0);
  for (int i = 0; i < 3; ++i) {
    const RotationOrder one = order_of({i});
    const double in = angle(rng);
    double out;
    quaternion_to_euler(one, euler_to_quaternion(one, &in), &out);
    EXPECT_NEAR(out, in, 1e-12);
    for (int j = 0; j < 3; ++j) {
      if (j == i) continue;
      const RotationOrder two = order_of({i, j});
      const double in2[2] = {angle(rng), angle(rng)};
      double out2[2];
      quaternion_to_euler(two, euler_to_quaternion(two, in2), out2);
      EXPECT_QUAT_NEAR(euler_to_quaternion(two, out2), euler_to_quaternion(two, in2), 1e-9);
    }
  }
}

TEST(Euler, EmptyOrderIsIdentity) {
  const RotationOrder none;
  EXPECT_QUAT_NEAR(euler_to_quaternion(none, nullptr), Eigen::Quaterniond::Identity(), 0.0);
}

}  // namespace
}  // namespace mocarc::motion
