#include "codec/pga/pyramid_symbols.h"

#include <algorithm>
#include <limits>

#include "codec/pga/format.h"

namespace mocarc::codec::pga {

namespace {

void append_component_major(const std::vector<std::int32_t>& sample_major, int dimension,
                            std::vector<std::int32_t>& out) {
  const std::size_t samples = dimension > 0 ? sample_major.size() / dimension : 0;
  for (int c = 0; c < dimension; ++c) {
    for (std::size_t m = 0; m < samples; ++m) out.push_back(sample_major[m * dimension + c]);
  }
}

std::vector<std::int32_t> take_component_major(const std::vector<std::int32_t>& symbols,
                                               std::size_t& pos, std::size_t samples,
                                               int dimension) {
  std::vector<std::int32_t> sample_major(samples * dimension);
  for (int c = 0; c < dimension; ++c) {
    for (std::size_t m = 0; m < samples; ++m) sample_major[m * dimension + c] = symbols[pos++];
  }
  return sample_major;
}

}  // namespace

int pyramid_levels(std::size_t n) {
  int levels = 0;
  while (levels < kMaxPyramidLevels && (std::size_t{2} << levels) < n) ++levels;
  return levels;
}

math::PyramidQuantisation unit_quantisation(std::size_t n, double step, int dropped) {
  math::PyramidQuantisation q;
  q.levels = pyramid_levels(n);
  q.coarse_step = step;
  q.detail_steps.assign(q.levels, step);
  for (int l = 0; l < std::min(dropped, q.levels); ++l) {
    q.detail_steps[l] = std::numeric_limits<double>::infinity();
  }
  return q;
}

void append_symbols(const math::QuantisedPyramid& p, bool component_major,
                    std::vector<std::int32_t>& out) {
  const int dimension = component_major ? p.dimension : 1;
  append_component_major(p.coarse_symbols, dimension, out);
  for (const auto& level : p.detail_symbols) append_component_major(level, dimension, out);
}

std::size_t symbol_count(std::size_t n, int dimension, int dropped) {
  const int levels = pyramid_levels(n);
  std::size_t count = math::pyramid_coarse_count(n, levels);
  for (int l = dropped + 1; l <= levels; ++l) count += math::pyramid_detail_count(n, l);
  return count * dimension;
}

math::QuantisedPyramid take_pyramid(const std::vector<std::int32_t>& symbols, bool component_major,
                                    std::size_t& pos, std::size_t n, int dimension, bool rotations,
                                    double step, int dropped) {
  math::QuantisedPyramid p;
  p.rotations = rotations;
  p.dimension = dimension;
  p.sample_count = n;
  p.quantisation = unit_quantisation(n, step, dropped);
  const int levels = p.quantisation.levels;
  const int d = component_major ? dimension : 1;
  const std::size_t per = component_major ? 1 : dimension;
  p.coarse_symbols =
      take_component_major(symbols, pos, math::pyramid_coarse_count(n, levels) * per, d);
  for (int l = 1; l <= levels; ++l) {
    if (l <= dropped) {
      p.detail_symbols.emplace_back();
    } else {
      p.detail_symbols.push_back(
          take_component_major(symbols, pos, math::pyramid_detail_count(n, l) * per, d));
    }
  }
  return p;
}

Eigen::MatrixXd normalised(const Eigen::MatrixXd& samples, const std::vector<double>& row_steps) {
  Eigen::MatrixXd out = samples;
  for (Eigen::Index r = 0; r < out.rows(); ++r) out.row(r) /= row_steps[r];
  return out;
}

void denormalise(Eigen::MatrixXd& m, const std::vector<double>& row_steps) {
  for (Eigen::Index r = 0; r < m.rows(); ++r) m.row(r) *= row_steps[r];
}

Status decode_rows(const math::QuantisedPyramid& q, const std::vector<double>& row_steps,
                   Eigen::MatrixXd& out) {
  out.resize(q.dimension, static_cast<Eigen::Index>(q.sample_count));
  MOCARC_RETURN_IF_ERROR(math::decode(q, out));
  denormalise(out, row_steps);
  return Status::success();
}

}  // namespace mocarc::codec::pga
