#include "codec/quantize.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace mocarc::codec {
namespace {

TEST(Quantize, RoundsToTheNearestMultipleAndErrsByHalfAStepAtMost) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-500.0, 500.0);
  for (double step : {0.001, 0.37, 2.0}) {
    for (int i = 0; i < 1000; ++i) {
      const double v = u(rng);
      std::int64_t q = 0;
      ASSERT_TRUE(quantize(v, step, q));
      EXPECT_LE(std::abs(dequantize(q, step) - v), step / 2 * (1 + 1e-12));
    }
  }
}

TEST(Quantize, RefusesValuesBeyondTheRange) {
  std::int64_t q = 0;
  EXPECT_FALSE(quantize(1e9, 1e-9, q));
  EXPECT_FALSE(quantize(std::nan(""), 1.0, q));
  EXPECT_FALSE(quantize(1.0, 0.0, q));
  EXPECT_TRUE(quantize(-1e9, 1e-6, q));
  EXPECT_EQ(q, -1'000'000'000'000'000);
}

TEST(Predictors, ReconstructTheirResidualsExactly) {
  const std::vector<std::int64_t> q = {
      5, 7, 12, 12, -3, 1000, 999, 0, kMaxQuantized, -kMaxQuantized};
  for (Predictor p : {Predictor::kPrevious, Predictor::kLinear}) {
    // Two interleaved channels (stride 2): the second is the first negated.
    std::vector<std::int64_t> interleaved;
    for (std::int64_t v : q) {
      interleaved.push_back(v);
      interleaved.push_back(-v);
    }
    std::vector<std::int64_t> residual(q.size());
    predict_residuals(p, interleaved.data() + 1, q.size(), 2, residual.data());
    std::vector<std::int64_t> back(interleaved.size(), 0);
    for (std::size_t t = 0; t < q.size(); ++t) {
      ASSERT_TRUE(reconstruct_sample(p, t, 2, residual[t], back.data() + 2 * t + 1));
      EXPECT_EQ(back[2 * t + 1], -q[t]);
    }
  }
  // Linear prediction of a constant-velocity run leaves zeros after the first two samples.
  const std::vector<std::int64_t> ramp = {3, 8, 13, 18, 23};
  std::vector<std::int64_t> r(ramp.size());
  predict_residuals(Predictor::kLinear, ramp.data(), ramp.size(), 1, r.data());
  EXPECT_EQ(r, (std::vector<std::int64_t>{3, 5, 0, 0, 0}));
}

TEST(Predictors, RejectResidualsThatLeaveTheRange) {
  std::int64_t q[2] = {kMaxQuantized, 0};
  EXPECT_FALSE(reconstruct_sample(Predictor::kPrevious, 1, 1, 1, q + 1));
  EXPECT_FALSE(reconstruct_sample(Predictor::kPrevious, 0, 1, INT64_MAX, q));
  EXPECT_FALSE(reconstruct_sample(Predictor::kPrevious, 0, 1, INT64_MIN, q));
  EXPECT_TRUE(reconstruct_sample(Predictor::kPrevious, 1, 1, -1, q + 1));
  EXPECT_EQ(q[1], kMaxQuantized - 1);
}

}  // namespace
}  // namespace mocarc::codec
