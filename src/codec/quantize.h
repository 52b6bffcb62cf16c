// Uniform scalar quantization of channel values and the prediction along time of the quantized
// integers, shared by the reference encoder (which also uses them in its rate search) and decoder.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

namespace mocarc::codec {

// |q| stays below 2^52, where every integer is a double and q * step loses nothing to the int.
inline constexpr std::int64_t kMaxQuantized = std::int64_t{1} << 52;

// q = round(v / step); false when the quotient is not finite or beyond kMaxQuantized.
inline bool quantize(double value, double step, std::int64_t& q) {
  const double scaled = std::nearbyint(value / step);
  if (!(std::fabs(scaled) <= static_cast<double>(kMaxQuantized))) return false;
  q = static_cast<std::int64_t>(scaled);
  return true;
}

inline double dequantize(std::int64_t q, double step) { return static_cast<double>(q) * step; }

// Prediction of sample t of one channel from the samples before it in the same block.
enum class Predictor : std::uint8_t {
  kPrevious = 0,  // q[t-1] (delta coding)
  kLinear = 1,    // 2 q[t-1] - q[t-2]: constant velocity; q[t-1] at t = 1
};

// Residuals of `n` samples read at `stride` (the first sample is predicted as 0: absolute).
inline void predict_residuals(Predictor predictor, const std::int64_t* q, std::size_t n,
                              std::size_t stride, std::int64_t* residual) {
  for (std::size_t t = 0; t < n; ++t) {
    std::int64_t prediction = 0;
    if (t >= 1) prediction = q[(t - 1) * stride];
    if (t >= 2 && predictor == Predictor::kLinear) {
      prediction = 2 * q[(t - 1) * stride] - q[(t - 2) * stride];
    }
    residual[t] = q[t * stride] - prediction;
  }
}

// Inverse of predict_residuals for one sample: q[t] from its residual and the samples before it
// (q points at sample t; the previous ones are at q - stride, q - 2 stride). False when the result
// leaves [-kMaxQuantized, kMaxQuantized] (only corrupt input does that).
inline bool reconstruct_sample(Predictor predictor, std::size_t t, std::size_t stride,
                               std::int64_t residual, std::int64_t* q) {
  // Bounded operands keep every sum below 2^63: |prediction| <= 3 * 2^52, |residual| <= 2^60.
  if (residual > (std::int64_t{1} << 60) || residual < -(std::int64_t{1} << 60)) return false;
  std::int64_t prediction = 0;
  if (t >= 1) prediction = q[-static_cast<std::ptrdiff_t>(stride)];
  if (t >= 2 && predictor == Predictor::kLinear) {
    prediction = 2 * prediction - q[-2 * static_cast<std::ptrdiff_t>(stride)];
  }
  const std::int64_t value = prediction + residual;
  if (value > kMaxQuantized || value < -kMaxQuantized) return false;
  *q = value;
  return true;
}

}  // namespace mocarc::codec
