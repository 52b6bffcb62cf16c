// A pyramid's symbols in a block's streams: how many, in which order, and back to a pyramid;
// pyramids of vectors are coded at unit step on rows divided by their steps.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/error.h"
#include "math/pyramid.h"

namespace mocarc::codec::pga {

int pyramid_levels(std::size_t n);

// The finest `dropped` levels are omitted (no symbols; the decoder interpolates), as the paper
// drops the highest levels of detail where the error target allows.
math::PyramidQuantisation unit_quantisation(std::size_t n, double step, int dropped);

// Symbols of a quantised pyramid, coarse first, then levels finest first. Residual streams lay
// each level out component by component (component_major; one joint axis's corrections are
// alike, and zstd gains 7 to 11% there); the others keep the pyramid's sample-major order, which
// measured smaller.
void append_symbols(const math::QuantisedPyramid& p, bool component_major,
                    std::vector<std::int32_t>& out);

// How many symbols a pyramid of `dimension` components over n samples has.
std::size_t symbol_count(std::size_t n, int dimension, int dropped);

// Rebuilds a pyramid of `dimension` components over n samples from symbols at `pos`.
math::QuantisedPyramid take_pyramid(const std::vector<std::int32_t>& symbols, bool component_major,
                                    std::size_t& pos, std::size_t n, int dimension, bool rotations,
                                    double step, int dropped);

// Divides each row of `samples` by its step: the pyramid then quantises with step 1.
Eigen::MatrixXd normalised(const Eigen::MatrixXd& samples, const std::vector<double>& row_steps);

void denormalise(Eigen::MatrixXd& m, const std::vector<double>& row_steps);

// Decodes a vector pyramid of `rows` components at unit step and scales rows back.
Status decode_rows(const math::QuantisedPyramid& q, const std::vector<double>& row_steps,
                   Eigen::MatrixXd& out);

}  // namespace mocarc::codec::pga
