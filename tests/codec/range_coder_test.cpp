#include "codec/range_coder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace mocarc::codec {
namespace {

// Bits that are 1 with probability p, and the entropy of that source in bytes.
std::vector<int> skewed_bits(std::size_t n, double p, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::bernoulli_distribution one(p);
  std::vector<int> bits(n);
  for (int& b : bits) b = one(rng) ? 1 : 0;
  return bits;
}

double entropy_bytes(std::size_t n, double p) {
  return static_cast<double>(n) * -(p * std::log2(p) + (1 - p) * std::log2(1 - p)) / 8.0;
}

// What CountingBitModel is measured against below: 12-bit probabilities that move 1/16 of the way
// to each bit from the start.
class FixedRateModel {
 public:
  static constexpr int kBits = 12;
  static constexpr std::uint32_t kOne = 1u << kBits;
  std::uint32_t p0() const { return p0_; }
  void update(int bit) {
    if (bit == 0) {
      p0_ += (kOne - p0_) >> 4;
    } else {
      p0_ -= p0_ >> 4;
    }
  }

 private:
  std::uint16_t p0_ = kOne / 2;
};

template <class Model>
std::size_t coded_size(const std::vector<int>& bits) {
  RangeEncoder enc;
  Model model;
  for (int b : bits) enc.bit(model, b);
  return enc.finish().size();
}

TEST(RangeCoder, RoundTripsAdaptiveAndDirectBits) {
  for (const double p : {0.5, 0.2, 0.03, 0.999}) {
    const std::vector<int> bits = skewed_bits(20000, p, 11);
    RangeEncoder enc;
    CountingBitModel model;
    std::mt19937 rng(5);
    std::vector<std::uint32_t> raw;
    for (std::size_t i = 0; i < bits.size(); ++i) {
      enc.bit(model, bits[i]);
      if (i % 97 == 0) {
        raw.push_back(rng() & 0xFFFFFFu);
        enc.direct_bits(raw.back(), 24);
      }
    }
    const Bytes coded = enc.finish();
    RangeDecoder dec(coded);
    CountingBitModel decoder_model;
    std::size_t r = 0;
    for (std::size_t i = 0; i < bits.size(); ++i) {
      ASSERT_EQ(dec.bit(decoder_model), bits[i]) << p << " bit " << i;
      if (i % 97 == 0) {
        ASSERT_EQ(dec.direct_bits(24), raw[r++]) << p << " bit " << i;
      }
    }
  }
}

TEST(RangeCoder, SkewedBitsCostCloseToTheirEntropy) {
  // Where a byte-oriented coder spends at least a bit per symbol, the adaptive model spends
  // about the entropy: within 20% of it, plus the flush (a model that keeps adapting, by 1/32
  // per bit, follows changing statistics and pays for it on a steady source).
  for (const double p : {0.2, 0.05, 0.01}) {
    const std::size_t n = 100000;
    const std::vector<int> bits = skewed_bits(n, p, 3);
    RangeEncoder enc;
    CountingBitModel model;
    for (int b : bits) enc.bit(model, b);
    const double size = static_cast<double>(enc.finish().size());
    EXPECT_LT(size, 1.2 * entropy_bytes(n, p) + 8) << p;
    EXPECT_GT(size, 0.95 * entropy_bytes(n, p)) << p;  // no coder beats the entropy
  }
}

TEST(RangeCoder, EmptyAndAllZeroStreamsAreShort) {
  RangeEncoder empty;
  EXPECT_LE(empty.finish().size(), 4u);
  RangeEncoder zeros;
  CountingBitModel model;
  for (int i = 0; i < 10000; ++i) zeros.bit(model, 0);
  EXPECT_LT(zeros.finish().size(), 40u);
}

TEST(RangeCoder, ACutStreamStillDecodesItsPrefixAndAnyBytesDecodeTheSameTwice) {
  // The decoder reads past the end as zeros: a stream cut to half its bytes still gives the
  // bits that the kept bytes decide (the first 1,000 of 20,000 here), and never reads beyond.
  const std::vector<int> bits = skewed_bits(20000, 0.3, 8);
  RangeEncoder enc;
  CountingBitModel model;
  for (int b : bits) enc.bit(model, b);
  Bytes coded = enc.finish();
  coded.resize(coded.size() / 2);
  RangeDecoder cut(coded);
  CountingBitModel cut_model;
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(cut.bit(cut_model), bits[i]) << i;
  for (int i = 1000; i < 20000; ++i) cut.bit(cut_model);
  // Garbage and empty input decode to some bits, the same ones each time.
  std::mt19937 rng(9);
  for (int round = 0; round < 200; ++round) {
    Bytes data(rng() % 12);
    for (auto& b : data) b = static_cast<std::uint8_t>(rng());
    std::vector<int> first, second;
    for (std::vector<int>* out : {&first, &second}) {
      RangeDecoder dec(data);
      CountingBitModel m;
      for (int i = 0; i < 500; ++i) out->push_back(dec.bit(m));
      out->push_back(static_cast<int>(dec.direct_bits(24)));
    }
    EXPECT_EQ(first, second) << round;
  }
}

// The model starts as the Krichevsky-Trofimov estimate (zeros + 1/2) / (bits + 1).
TEST(CountingBitModel, FollowsTheRunningFrequencyUntilItsLastStep) {
  CountingBitModel model;
  const std::vector<int> bits = skewed_bits(30, 0.3, 2);
  int zeros = 0;
  for (std::size_t n = 0; n < bits.size(); ++n) {
    model.update(bits[n]);
    zeros += bits[n] == 0;
    const double expected = (zeros + 0.5) / static_cast<double>(n + 2);
    EXPECT_NEAR(model.p0() / static_cast<double>(CountingBitModel::kOne), expected, 0.01) << n;
  }
}

// A short section's bits learn faster under the counting model; a long one costs about the same.
TEST(CountingBitModel, ShortSkewedStreamsCostLessThanUnderTheFixedRate) {
  for (const double p : {0.1, 0.02}) {
    std::size_t counting = 0, fixed = 0;
    for (std::uint32_t seed = 0; seed < 20; ++seed) {
      const std::vector<int> bits = skewed_bits(300, p, seed);
      counting += coded_size<CountingBitModel>(bits);
      fixed += coded_size<FixedRateModel>(bits);
    }
    // Each stream's flush (a few bytes) is the same under both.
    EXPECT_LT(static_cast<double>(counting), 0.98 * static_cast<double>(fixed)) << p;
    const std::vector<int> long_bits = skewed_bits(100000, p, 1);
    EXPECT_LT(static_cast<double>(coded_size<CountingBitModel>(long_bits)),
              1.02 * static_cast<double>(coded_size<FixedRateModel>(long_bits)))
        << p;
  }
}

}  // namespace
}  // namespace mocarc::codec
