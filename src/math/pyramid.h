// Interpolating multiscale pyramids of sampled trajectories (Rahman et al. 2005), for R^d
// (positions) and SO(3) (orientations): the trajectory coding of Tournier et al. 2008, Sec. 2.
//
// Level structure over samples x_0..x_{N-1} and L levels: the coarse samples are those at indices
// multiple of 2^L. Going finer, level l (L down to 1; stride s = 2^l, h = s/2) predicts each odd
// sample i = m s + h < N from the known samples at i-3h, i-h, i+h, i+3h and stores the detail
// (R^d: x_i - pred; SO(3): log(pred^-1 x_i), a body-frame tangent vector at pred). Prediction:
//   all four neighbours:           (-x_{i-3h} + 9 x_{i-h} + 9 x_{i+h} - x_{i+3h}) / 16  (cubic)
//   no i-3h (left boundary):       (3 x_{i-h} + 6 x_{i+h} - x_{i+3h}) / 8            (quadratic)
//   no i+3h (right boundary):      (-x_{i-3h} + 6 x_{i-h} + 3 x_{i+h}) / 8           (quadratic)
//   only i-h and i+h:              (x_{i-h} + x_{i+h}) / 2                           (linear)
//   no i+h (tail), i-3h known:     (3 x_{i-h} - x_{i-3h}) / 2           (linear extrapolation)
//   only i-h:                      x_{i-h}                                           (constant)
// For SO(3) the neighbours are log-mapped at x_{i-h}, combined with these weights, and mapped
// back: pred = x_{i-h} exp(sum_n w_n log(x_{i-h}^-1 x_n)). Any N works (0 and 1 included); a
// level with no odd sample has an empty detail block.
//
// Details are stored finest first: details[0] is level 1 (stride 2), details[L-1] level L.
// The quantised path is closed-loop: each detail is quantised against the prediction made from
// samples already reconstructed from symbols, exactly as the decoder will, so errors do not pile
// up across levels and decode() reproduces the encoder's reconstruction bit for bit.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "core/error.h"

namespace mocarc::math {

// Samples per level for N samples and L levels.
std::size_t pyramid_coarse_count(std::size_t sample_count, int levels);
// Odd samples of `level` (1 = finest) for N samples.
std::size_t pyramid_detail_count(std::size_t sample_count, int level);

struct VectorPyramid {
  std::size_t sample_count = 0;
  int levels = 0;
  Eigen::MatrixXd coarse;                // d x pyramid_coarse_count
  std::vector<Eigen::MatrixXd> details;  // [l-1]: d x pyramid_detail_count(l)
};

struct RotationPyramid {
  std::size_t sample_count = 0;
  int levels = 0;
  std::vector<Eigen::Quaterniond> coarse;
  std::vector<Eigen::Matrix3Xd> details;  // [l-1]: tangent vectors, radians
};

// samples: d x N, one column per sample. levels >= 0.
VectorPyramid decompose(Eigen::Ref<const Eigen::MatrixXd> samples, int levels);
// out: d x N. The exact inverse of decompose (to rounding) with the details given; zero some
// detail blocks to drop levels.
void reconstruct(const VectorPyramid& pyramid, Eigen::Ref<Eigen::MatrixXd> out);

RotationPyramid decompose(std::span<const Eigen::Quaterniond> samples, int levels);
void reconstruct(const RotationPyramid& pyramid, std::span<Eigen::Quaterniond> out);

// Sets the finest `count` detail levels to zero (the paper's "omitting the highest levels").
void drop_finest_levels(VectorPyramid& pyramid, int count);
void drop_finest_levels(RotationPyramid& pyramid, int count);

struct PyramidQuantisation {
  int levels = 0;
  // Step of the coarse samples, coded closed-loop as differences from the previous reconstructed
  // coarse sample (the first from zero / identity). Sample units, or radians for SO(3).
  double coarse_step = 1.0;
  // One step per detail level, finest first (detail_steps[0] is level 1). A step of 0, negative
  // or infinite drops the level: no symbols, zero details.
  std::vector<double> detail_steps;
  Status validate() const;
};

struct QuantisedPyramid {
  bool rotations = false;  // SO(3) trajectory (dimension 3) or R^d
  int dimension = 0;
  std::size_t sample_count = 0;
  PyramidQuantisation quantisation;
  // Sample-major: coarse_symbols[m * dimension + c] is component c of coarse sample m.
  std::vector<std::int32_t> coarse_symbols;
  // [l-1]: pyramid_detail_count(l) * dimension symbols, sample-major, empty for a dropped level.
  std::vector<std::vector<std::int32_t>> detail_symbols;
};

// Quantises `samples` (d x N) closed-loop into `quantised`; writes the decoder's reconstruction
// to `reconstruction` when given (d x N). Errors: settings invalid, non-finite samples, a symbol
// outside int32. Per component, |reconstruction - sample| <= step/2 (the step of the sample's
// level, coarse_step for coarse samples) up to rounding.
Status encode_closed_loop(Eigen::Ref<const Eigen::MatrixXd> samples,
                          const PyramidQuantisation& quantisation, QuantisedPyramid* quantised,
                          Eigen::MatrixXd* reconstruction = nullptr);

// Called for each odd sample, in decoding order, once its symbols are rounded and before it is
// reconstructed (as prediction + symbol * step): an encoder may replace symbols, for example with
// 0 where its own error target still holds. `index` is the sample's index, `prediction` its
// prediction from the samples already reconstructed, `value` the sample itself.
using DetailChooser =
    std::function<void(int level, std::size_t index, const Eigen::VectorXd& prediction,
                       Eigen::Ref<const Eigen::VectorXd> value, std::span<std::int32_t> symbols)>;
// As above, with `choose` deciding each detail's symbols. Only the error bound changes: a sample
// whose symbols were replaced errs by what the chooser allowed.
Status encode_closed_loop(Eigen::Ref<const Eigen::MatrixXd> samples,
                          const PyramidQuantisation& quantisation, const DetailChooser& choose,
                          QuantisedPyramid* quantised, Eigen::MatrixXd* reconstruction);
// SO(3): the quantised quantities are tangent vectors, so the geodesic error of a sample is at
// most sqrt(3) step / 2.
Status encode_closed_loop(std::span<const Eigen::Quaterniond> samples,
                          const PyramidQuantisation& quantisation, QuantisedPyramid* quantised,
                          std::vector<Eigen::Quaterniond>* reconstruction = nullptr);

// The same for SO(3): `prediction` is the sample's predicted rotation (not yet normalised), and
// the sample is reconstructed as (prediction exp(symbols * step)).normalized().
using RotationDetailChooser =
    std::function<void(int level, std::size_t index, const Eigen::Quaterniond& prediction,
                       const Eigen::Quaterniond& value, std::span<std::int32_t> symbols)>;
Status encode_closed_loop(std::span<const Eigen::Quaterniond> samples,
                          const PyramidQuantisation& quantisation,
                          const RotationDetailChooser& choose, QuantisedPyramid* quantised,
                          std::vector<Eigen::Quaterniond>* reconstruction);

// The decoder: bit-identical to the encoder's reconstruction. out: dimension x sample_count, or
// sample_count rotations. Fails with kCorrupt when the symbol arrays do not fit the header.
Status decode(const QuantisedPyramid& quantised, Eigen::Ref<Eigen::MatrixXd> out);
Status decode(const QuantisedPyramid& quantised, std::span<Eigen::Quaterniond> out);

}  // namespace mocarc::math
