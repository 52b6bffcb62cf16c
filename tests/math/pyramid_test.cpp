#include "math/pyramid.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "math/so3.h"

namespace mocarc::math {
namespace {

const std::size_t kLengths[] = {0, 1, 2, 3, 4, 5, 6, 9, 17, 31, 33, 100};
const int kLevels[] = {0, 1, 2, 3, 6, 9};

Eigen::MatrixXd random_walk(int dimension, std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd x(dimension, static_cast<Eigen::Index>(n));
  Eigen::VectorXd velocity = Eigen::VectorXd::Zero(dimension);
  Eigen::VectorXd at = Eigen::VectorXd::Zero(dimension);
  for (std::size_t i = 0; i < n; ++i) {
    for (int c = 0; c < dimension; ++c) velocity[c] = 0.9 * velocity[c] + 0.3 * normal(rng);
    at += velocity;
    x.col(i) = at;
  }
  return x;
}

std::vector<Eigen::Quaterniond> random_rotation_walk(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  std::vector<Eigen::Quaterniond> q;
  Eigen::Quaterniond at = so3_exp({1.0, -2.0, 0.5});
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) velocity[c] = 0.9 * velocity[c] + 0.08 * normal(rng);
    at = (at * so3_exp(velocity)).normalized();
    q.push_back(at);
  }
  return q;
}

// The level that codes sample i: 0 for coarse samples, else 1 + trailing zeros of i.
int level_of(std::size_t i, int levels) {
  if (i % (std::size_t{1} << levels) == 0) return 0;
  return 1 + std::countr_zero(i);
}

TEST(Pyramid, CountsCoverEverySampleOnce) {
  for (const std::size_t n : kLengths) {
    for (const int levels : kLevels) {
      std::size_t total = pyramid_coarse_count(n, levels);
      for (int l = 1; l <= levels; ++l) total += pyramid_detail_count(n, l);
      EXPECT_EQ(total, n) << n << " " << levels;
    }
  }
}

TEST(Pyramid, VectorRoundTripIsExact) {
  for (const std::size_t n : kLengths) {
    for (const int levels : kLevels) {
      const Eigen::MatrixXd x = random_walk(3, n, n + 7 * levels);
      const VectorPyramid pyramid = decompose(x, levels);
      ASSERT_EQ(pyramid.details.size(), static_cast<std::size_t>(levels));
      Eigen::MatrixXd out(3, static_cast<Eigen::Index>(n));
      reconstruct(pyramid, out);
      if (n > 0) {
        EXPECT_LE((out - x).cwiseAbs().maxCoeff(), 1e-12) << n << " " << levels;
      }
    }
  }
}

TEST(Pyramid, RotationRoundTripIsExact) {
  for (const std::size_t n : kLengths) {
    for (const int levels : kLevels) {
      const std::vector<Eigen::Quaterniond> q = random_rotation_walk(n, n + 3 * levels);
      const RotationPyramid pyramid = decompose(q, levels);
      std::vector<Eigen::Quaterniond> out(n);
      reconstruct(pyramid, out);
      for (std::size_t i = 0; i < n; ++i)
        EXPECT_LE(so3_distance(out[i], q[i]), 1e-12) << n << " " << levels << " " << i;
    }
  }
}

TEST(Pyramid, PredictorsReproduceLowOrderData) {
  // Quadratics: with N - 1 a multiple of 2^L (no tail) and at least three coarse samples past the
  // first (no two-point stencil), every stencil is at least quadratic and all details vanish.
  const std::size_t n = 33;
  Eigen::MatrixXd x(2, n);
  for (std::size_t i = 0; i < n; ++i) {
    const double s = static_cast<double>(i);
    x.col(i) << 0.5 * s * s - 3.0 * s + 2.0, -0.1 * s * s + s;
  }
  for (const int levels : {1, 2, 3}) {
    const VectorPyramid pyramid = decompose(x, levels);
    for (const auto& d : pyramid.details) EXPECT_LE(d.cwiseAbs().maxCoeff(), 1e-10) << levels;
  }
  // Cubics: the interior 4-point stencil is exact; count the zero details at level 1.
  Eigen::MatrixXd cubic(1, n);
  for (std::size_t i = 0; i < n; ++i) cubic(0, i) = std::pow(static_cast<double>(i), 3) * 0.01;
  const VectorPyramid pyramid = decompose(cubic, 1);
  for (Eigen::Index p = 1; p + 1 < pyramid.details[0].cols(); ++p)
    EXPECT_NEAR(pyramid.details[0](0, p), 0.0, 1e-10) << p;
  EXPECT_GT(std::abs(pyramid.details[0](0, 0)), 1e-4);  // the quadratic boundary stencil is not
  // A geodesic of SO(3) has zero details: tangent interpolation is exact on it.
  std::vector<Eigen::Quaterniond> geodesic;
  const Eigen::Quaterniond start = so3_exp({0.3, 0.2, -1.0});
  for (std::size_t i = 0; i < n; ++i)
    geodesic.push_back(start * so3_exp(0.01 * static_cast<double>(i) * Eigen::Vector3d(1, 2, 2)));
  const RotationPyramid rotations = decompose(geodesic, 4);
  for (const auto& d : rotations.details) EXPECT_LE(d.cwiseAbs().maxCoeff(), 1e-12);
}

PyramidQuantisation steps_for(int levels, double finest, double coarse_step) {
  PyramidQuantisation q;
  q.levels = levels;
  q.coarse_step = coarse_step;
  for (int l = 0; l < levels; ++l) q.detail_steps.push_back(finest * std::pow(0.7, l));
  return q;
}

TEST(Pyramid, ClosedLoopVectorErrorIsHalfAStepAndDecodeIsBitIdentical) {
  for (const std::size_t n : kLengths) {
    for (const int levels : {0, 1, 3, 5}) {
      const Eigen::MatrixXd x = 10.0 * random_walk(3, n, 100 + n);
      const PyramidQuantisation quantisation = steps_for(levels, 0.05, 0.01);
      QuantisedPyramid qp;
      Eigen::MatrixXd encoder_view;
      const Status status = encode_closed_loop(x, quantisation, &qp, &encoder_view);
      ASSERT_TRUE(status.ok()) << status.error().message;
      for (std::size_t i = 0; i < n; ++i) {
        const int level = level_of(i, levels);
        const double step =
            level == 0 ? quantisation.coarse_step : quantisation.detail_steps[level - 1];
        for (int c = 0; c < 3; ++c)
          EXPECT_LE(std::abs(encoder_view(c, i) - x(c, i)), 0.5 * step + 1e-12)
              << n << " " << levels << " " << i;
      }
      Eigen::MatrixXd decoded(3, static_cast<Eigen::Index>(n));
      ASSERT_TRUE(decode(qp, decoded).ok());
      if (n > 0) {
        EXPECT_EQ(std::memcmp(decoded.data(), encoder_view.data(), sizeof(double) * 3 * n), 0);
      }
    }
  }
}

TEST(Pyramid, ChooserSeesEveryDetailInDecodingOrderAndItsChoicesDecode) {
  const std::size_t n = 100;
  const int levels = 4;
  const Eigen::MatrixXd x = 10.0 * random_walk(2, n, 77);
  const PyramidQuantisation quantisation = steps_for(levels, 0.05, 0.01);
  std::vector<std::pair<int, std::size_t>> seen;
  std::vector<std::pair<std::size_t, Eigen::VectorXd>> zeroed;  // sample, its prediction
  const DetailChooser choose = [&](int level, std::size_t i, const Eigen::VectorXd& prediction,
                                   Eigen::Ref<const Eigen::VectorXd> value,
                                   std::span<std::int32_t> symbols) {
    seen.emplace_back(level, i);
    EXPECT_EQ(level, level_of(i, levels)) << i;
    EXPECT_EQ(value, x.col(static_cast<Eigen::Index>(i))) << i;
    ASSERT_EQ(symbols.size(), 2u);
    // The rounded symbols are what the chooser starts from.
    const double step = quantisation.detail_steps[level - 1];
    for (int c = 0; c < 2; ++c)
      EXPECT_EQ(symbols[c], std::round((value[c] - prediction[c]) / step)) << i;
    if (level <= 2 && i % 3 == 0) {
      symbols[0] = symbols[1] = 0;
      zeroed.emplace_back(i, prediction);
    }
  };
  QuantisedPyramid qp;
  Eigen::MatrixXd encoder_view;
  ASSERT_TRUE(encode_closed_loop(x, quantisation, choose, &qp, &encoder_view).ok());
  // Once per odd sample, coarsest level first, left to right within a level.
  std::size_t expected = 0;
  for (int level = 1; level <= levels; ++level) expected += pyramid_detail_count(n, level);
  EXPECT_EQ(seen.size(), expected);
  for (std::size_t k = 1; k < seen.size(); ++k) {
    EXPECT_TRUE(seen[k - 1].first > seen[k].first ||
                (seen[k - 1].first == seen[k].first && seen[k - 1].second < seen[k].second))
        << k;
  }
  // A zeroed sample is its prediction; the decoder reproduces the encoder bit for bit.
  ASSERT_FALSE(zeroed.empty());
  for (const auto& [i, prediction] : zeroed)
    EXPECT_EQ(encoder_view.col(static_cast<Eigen::Index>(i)), prediction) << i;
  Eigen::MatrixXd decoded(2, static_cast<Eigen::Index>(n));
  ASSERT_TRUE(decode(qp, decoded).ok());
  EXPECT_EQ(std::memcmp(decoded.data(), encoder_view.data(), sizeof(double) * 2 * n), 0);
  // Without a chooser the same symbols come out rounded, and differ where it zeroed them.
  QuantisedPyramid rounded;
  ASSERT_TRUE(encode_closed_loop(x, quantisation, &rounded).ok());
  EXPECT_NE(rounded.detail_symbols[0], qp.detail_symbols[0]);
  EXPECT_EQ(rounded.coarse_symbols, qp.coarse_symbols);
}

TEST(Pyramid, RotationChooserChoicesDecodeBitForBit) {
  const std::size_t n = 65;
  const int levels = 3;
  const std::vector<Eigen::Quaterniond> q = random_rotation_walk(n, 21);
  const PyramidQuantisation quantisation = steps_for(levels, 0.01, 0.005);
  std::size_t calls = 0, zeroed = 0;
  std::vector<Eigen::Quaterniond> predictions(n);
  const RotationDetailChooser choose =
      [&](int level, std::size_t i, const Eigen::Quaterniond& prediction,
          const Eigen::Quaterniond& value, std::span<std::int32_t> symbols) {
        ++calls;
        EXPECT_EQ(level, level_of(i, levels)) << i;
        EXPECT_EQ(value.coeffs(), q[i].coeffs()) << i;
        predictions[i] = prediction;
        if (level == 1 && i % 4 == 1) {
          symbols[0] = symbols[1] = symbols[2] = 0;
          ++zeroed;
        }
      };
  QuantisedPyramid qp;
  std::vector<Eigen::Quaterniond> encoder_view;
  ASSERT_TRUE(encode_closed_loop(q, quantisation, choose, &qp, &encoder_view).ok());
  std::size_t odd = 0;
  for (int level = 1; level <= levels; ++level) odd += pyramid_detail_count(n, level);
  EXPECT_EQ(calls, odd);
  EXPECT_GT(zeroed, 10u);
  for (std::size_t i = 1; i < n; i += 4)
    EXPECT_EQ(encoder_view[i].coeffs(), predictions[i].normalized().coeffs()) << i;
  std::vector<Eigen::Quaterniond> decoded(n);
  ASSERT_TRUE(decode(qp, decoded).ok());
  for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(decoded[i].coeffs(), encoder_view[i].coeffs()) << i;
}

TEST(Pyramid, ClosedLoopErrorDoesNotAccumulateAcrossLevels) {
  // Coarse steps on every level: an open-loop quantiser would add the errors of the levels a
  // sample is predicted through; closed loop keeps each sample within its own step.
  const Eigen::MatrixXd x = 5.0 * random_walk(3, 257, 9);
  PyramidQuantisation quantisation = steps_for(8, 0.5, 0.5);
  for (double& s : quantisation.detail_steps) s = 0.5;
  QuantisedPyramid qp;
  Eigen::MatrixXd view;
  ASSERT_TRUE(encode_closed_loop(x, quantisation, &qp, &view).ok());
  EXPECT_LE((view - x).cwiseAbs().maxCoeff(), 0.25 + 1e-12);
  // Some symbols are non-zero (the test would be vacuous otherwise).
  int nonzero = 0;
  for (const auto& level : qp.detail_symbols)
    for (const std::int32_t s : level) nonzero += s != 0;
  EXPECT_GT(nonzero, 10);
}

TEST(Pyramid, DroppedLevelsHaveNoSymbolsAndDecodeTheSame) {
  const Eigen::MatrixXd x = random_walk(3, 100, 11);
  PyramidQuantisation quantisation = steps_for(4, 0.02, 0.01);
  quantisation.detail_steps[0] = 0.0;
  quantisation.detail_steps[1] = std::numeric_limits<double>::infinity();
  QuantisedPyramid qp;
  Eigen::MatrixXd view;
  ASSERT_TRUE(encode_closed_loop(x, quantisation, &qp, &view).ok());
  EXPECT_TRUE(qp.detail_symbols[0].empty());
  EXPECT_TRUE(qp.detail_symbols[1].empty());
  EXPECT_EQ(qp.detail_symbols[2].size(), pyramid_detail_count(100, 3) * 3);
  Eigen::MatrixXd decoded(3, 100);
  ASSERT_TRUE(decode(qp, decoded).ok());
  EXPECT_EQ(std::memcmp(decoded.data(), view.data(), sizeof(double) * 300), 0);
  // Dropping levels of the float pyramid agrees with the unquantised view of it.
  VectorPyramid pyramid = decompose(x, 4);
  drop_finest_levels(pyramid, 2);
  Eigen::MatrixXd smooth(3, 100);
  reconstruct(pyramid, smooth);
  EXPECT_LE((smooth - x).cwiseAbs().maxCoeff(), 5.0);
  EXPECT_GT((smooth - x).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(Pyramid, ClosedLoopRotationsWithinStepAndBitIdentical) {
  for (const std::size_t n : kLengths) {
    for (const int levels : {0, 2, 4}) {
      const std::vector<Eigen::Quaterniond> q = random_rotation_walk(n, 200 + n);
      const PyramidQuantisation quantisation = steps_for(levels, 0.004, 0.002);
      QuantisedPyramid qp;
      std::vector<Eigen::Quaterniond> view;
      const Status status = encode_closed_loop(q, quantisation, &qp, &view);
      ASSERT_TRUE(status.ok()) << status.error().message;
      for (std::size_t i = 0; i < n; ++i) {
        const int level = level_of(i, levels);
        const double step =
            level == 0 ? quantisation.coarse_step : quantisation.detail_steps[level - 1];
        EXPECT_LE(so3_distance(view[i], q[i]), std::sqrt(3.0) * 0.5 * step + 1e-12);
      }
      std::vector<Eigen::Quaterniond> decoded(n);
      ASSERT_TRUE(decode(qp, decoded).ok());
      for (std::size_t i = 0; i < n; ++i)
        EXPECT_EQ(std::memcmp(decoded[i].coeffs().data(), view[i].coeffs().data(), 32), 0);
    }
  }
}

TEST(Pyramid, HostileHeadersAndBadSettingsFail) {
  const Eigen::MatrixXd x = random_walk(3, 17, 12);
  QuantisedPyramid qp;
  ASSERT_TRUE(encode_closed_loop(x, steps_for(2, 0.1, 0.1), &qp).ok());
  Eigen::MatrixXd out(3, 17);
  QuantisedPyramid truncated = qp;
  truncated.detail_symbols[1].pop_back();
  const Status status = decode(truncated, out);
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(status.error().message.find("level 2"), std::string::npos) << status.error().message;
  QuantisedPyramid wrong_count = qp;
  wrong_count.sample_count = 18;
  EXPECT_FALSE(decode(wrong_count, out).ok());
  std::vector<Eigen::Quaterniond> rotations(17);
  EXPECT_FALSE(decode(qp, rotations).ok());  // vectors are not rotations
  Eigen::MatrixXd wrong_shape(2, 17);
  EXPECT_FALSE(decode(qp, wrong_shape).ok());

  PyramidQuantisation bad = steps_for(2, 0.1, 0.1);
  bad.detail_steps.pop_back();
  EXPECT_FALSE(encode_closed_loop(x, bad, &qp).ok());
  bad = steps_for(2, 0.1, 0.0);
  EXPECT_FALSE(encode_closed_loop(x, bad, &qp).ok());
  Eigen::MatrixXd nan = x;
  nan(1, 5) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(encode_closed_loop(nan, steps_for(2, 0.1, 0.1), &qp).ok());
  // A step so fine the symbols overflow int32.
  const Status overflow = encode_closed_loop(1e6 * x, steps_for(2, 1e-9, 1e-9), &qp);
  ASSERT_FALSE(overflow.ok());
  EXPECT_NE(overflow.error().message.find("int32"), std::string::npos);
}

}  // namespace
}  // namespace mocarc::math
