#include "math/pyramid.h"

#include <cassert>
#include <cmath>
#include <limits>
#include <string>

#include "math/so3.h"

namespace mocarc::math {
namespace {

constexpr int kMaxLevels = 30;

// The interpolating stencil of odd sample i at half-stride h (see the header's table). index[0] is
// always i - h, the left even neighbour, which SO(3) prediction uses as its base point.
struct Stencil {
  int count = 0;
  std::size_t index[4] = {};
  double weight[4] = {};
  void add(std::size_t at, double w) {
    index[count] = at;
    weight[count] = w;
    ++count;
  }
};

Stencil stencil_for(std::size_t i, std::size_t h, std::size_t n) {
  Stencil st;
  const bool has_left2 = i >= 3 * h;
  const bool has_right = i + h < n;
  const bool has_right2 = i + 3 * h < n;
  if (has_right) {
    if (has_left2 && has_right2) {
      st.add(i - h, 9.0 / 16.0);
      st.add(i + h, 9.0 / 16.0);
      st.add(i - 3 * h, -1.0 / 16.0);
      st.add(i + 3 * h, -1.0 / 16.0);
    } else if (has_right2) {
      st.add(i - h, 3.0 / 8.0);
      st.add(i + h, 6.0 / 8.0);
      st.add(i + 3 * h, -1.0 / 8.0);
    } else if (has_left2) {
      st.add(i - h, 6.0 / 8.0);
      st.add(i + h, 3.0 / 8.0);
      st.add(i - 3 * h, -1.0 / 8.0);
    } else {
      st.add(i - h, 0.5);
      st.add(i + h, 0.5);
    }
  } else if (has_left2) {
    st.add(i - h, 1.5);
    st.add(i - 3 * h, -0.5);
  } else {
    st.add(i - h, 1.0);
  }
  return st;
}

// Calls visit(level, position_in_level, sample_index, stencil) for every odd sample, coarsest
// level first, left to right: the order in which both encoder and decoder fill samples in.
template <typename Visit>
void for_each_odd_sample(std::size_t n, int levels, Visit&& visit) {
  for (int level = levels; level >= 1; --level) {
    const std::size_t h = std::size_t{1} << (level - 1);
    std::size_t position = 0;
    for (std::size_t i = h; i < n; i += 2 * h) visit(level, position++, i, stencil_for(i, h, n));
  }
}

// R^d prediction from columns of `known`, into a preallocated `prediction`.
template <typename Matrix>
void predict_vector(const Matrix& known, const Stencil& st, Eigen::VectorXd& prediction) {
  prediction = st.weight[0] * known.col(st.index[0]);
  for (int c = 1; c < st.count; ++c) prediction += st.weight[c] * known.col(st.index[c]);
}

// SO(3) prediction: tangent-space interpolation at the left even neighbour.
Eigen::Quaterniond predict_rotation(const Eigen::Quaterniond* known, const Stencil& st) {
  const Eigen::Quaterniond& base = known[st.index[0]];
  const Eigen::Quaterniond base_inverse = base.conjugate();
  Eigen::Vector3d u = Eigen::Vector3d::Zero();
  for (int c = 1; c < st.count; ++c) u += st.weight[c] * so3_log(base_inverse * known[st.index[c]]);
  return base * so3_exp(u);
}

bool level_dropped(double step) { return !(step > 0.0) || std::isinf(step); }

// round(value / step) as int32, or false when it does not fit.
bool quantise(double value, double step, std::int32_t* symbol) {
  const double q = std::round(value / step);
  if (!(std::abs(q) <= static_cast<double>(std::numeric_limits<std::int32_t>::max()))) return false;
  *symbol = static_cast<std::int32_t>(q);
  return true;
}

Error symbol_range_error(const char* where, std::size_t index, double value, double step) {
  return make_error(ErrorCode::kInvalidInput,
                    std::string("pyramid ") + where + " sample " + std::to_string(index) +
                        ": value " + std::to_string(value) + " at step " + std::to_string(step) +
                        " does not fit an int32 symbol");
}

Status check_layout(const QuantisedPyramid& qp) {
  const auto corrupt = [](const std::string& what) {
    return make_error(ErrorCode::kCorrupt, "quantised pyramid: " + what);
  };
  const PyramidQuantisation& qz = qp.quantisation;
  if (!qz.validate()) return corrupt(qz.validate().error().message);
  if (qp.dimension < 0 || (qp.rotations && qp.dimension != 3)) return corrupt("bad dimension");
  const std::size_t d = static_cast<std::size_t>(qp.dimension);
  if (qp.coarse_symbols.size() != pyramid_coarse_count(qp.sample_count, qz.levels) * d)
    return corrupt("coarse symbol count does not match the sample count");
  if (qp.detail_symbols.size() != static_cast<std::size_t>(qz.levels))
    return corrupt("detail level count does not match");
  for (int level = 1; level <= qz.levels; ++level) {
    const std::size_t expected = level_dropped(qz.detail_steps[level - 1])
                                     ? 0
                                     : pyramid_detail_count(qp.sample_count, level) * d;
    if (qp.detail_symbols[level - 1].size() != expected)
      return corrupt("level " + std::to_string(level) + " has " +
                     std::to_string(qp.detail_symbols[level - 1].size()) + " symbols, expected " +
                     std::to_string(expected));
  }
  return Status::success();
}

}  // namespace

std::size_t pyramid_coarse_count(std::size_t sample_count, int levels) {
  if (sample_count == 0) return 0;
  return (sample_count - 1) / (std::size_t{1} << levels) + 1;
}

std::size_t pyramid_detail_count(std::size_t sample_count, int level) {
  const std::size_t h = std::size_t{1} << (level - 1);
  return sample_count > h ? (sample_count - 1 - h) / (2 * h) + 1 : 0;
}

Status PyramidQuantisation::validate() const {
  if (levels < 0 || levels > kMaxLevels)
    return make_error(ErrorCode::kUsage,
                      "pyramid: levels must be in [0, 30], got " + std::to_string(levels));
  if (!(coarse_step > 0.0) || !std::isfinite(coarse_step))
    return make_error(ErrorCode::kUsage, "pyramid: coarse_step must be finite and > 0");
  if (detail_steps.size() != static_cast<std::size_t>(levels))
    return make_error(ErrorCode::kUsage, "pyramid: " + std::to_string(detail_steps.size()) +
                                             " detail steps for " + std::to_string(levels) +
                                             " levels");
  for (const double step : detail_steps)
    if (std::isnan(step)) return make_error(ErrorCode::kUsage, "pyramid: a detail step is NaN");
  return Status::success();
}

// --- R^d ---------------------------------------------------------------------------------------

VectorPyramid decompose(Eigen::Ref<const Eigen::MatrixXd> samples, int levels) {
  assert(levels >= 0 && levels <= kMaxLevels);
  const std::size_t n = static_cast<std::size_t>(samples.cols());
  const std::size_t stride = std::size_t{1} << levels;
  VectorPyramid pyramid;
  pyramid.sample_count = n;
  pyramid.levels = levels;
  const std::size_t coarse = pyramid_coarse_count(n, levels);
  pyramid.coarse.resize(samples.rows(), static_cast<Eigen::Index>(coarse));
  for (std::size_t m = 0; m < coarse; ++m) pyramid.coarse.col(m) = samples.col(m * stride);
  pyramid.details.resize(levels);
  for (int level = 1; level <= levels; ++level)
    pyramid.details[level - 1].resize(samples.rows(), pyramid_detail_count(n, level));
  Eigen::VectorXd prediction(samples.rows());
  for_each_odd_sample(n, levels,
                      [&](int level, std::size_t position, std::size_t i, const Stencil& st) {
                        predict_vector(samples, st, prediction);
                        pyramid.details[level - 1].col(position) = samples.col(i) - prediction;
                      });
  return pyramid;
}

void reconstruct(const VectorPyramid& pyramid, Eigen::Ref<Eigen::MatrixXd> out) {
  const std::size_t n = pyramid.sample_count;
  assert(static_cast<std::size_t>(out.cols()) == n);
  const std::size_t stride = std::size_t{1} << pyramid.levels;
  for (std::size_t m = 0; m < static_cast<std::size_t>(pyramid.coarse.cols()); ++m)
    out.col(m * stride) = pyramid.coarse.col(m);
  Eigen::VectorXd prediction(out.rows());
  for_each_odd_sample(n, pyramid.levels,
                      [&](int level, std::size_t position, std::size_t i, const Stencil& st) {
                        predict_vector(out, st, prediction);
                        out.col(i) = prediction + pyramid.details[level - 1].col(position);
                      });
}

void drop_finest_levels(VectorPyramid& pyramid, int count) {
  for (int l = 0; l < count && l < pyramid.levels; ++l) pyramid.details[l].setZero();
}

Status encode_closed_loop(Eigen::Ref<const Eigen::MatrixXd> samples,
                          const PyramidQuantisation& quantisation, QuantisedPyramid* quantised,
                          Eigen::MatrixXd* reconstruction) {
  return encode_closed_loop(samples, quantisation, DetailChooser{}, quantised, reconstruction);
}

Status encode_closed_loop(Eigen::Ref<const Eigen::MatrixXd> samples,
                          const PyramidQuantisation& quantisation, const DetailChooser& choose,
                          QuantisedPyramid* quantised, Eigen::MatrixXd* reconstruction) {
  MOCARC_RETURN_IF_ERROR(quantisation.validate());
  if (!samples.allFinite())
    return make_error(ErrorCode::kInvalidInput, "pyramid: samples are not all finite");
  const std::size_t n = static_cast<std::size_t>(samples.cols());
  const Eigen::Index d = samples.rows();
  QuantisedPyramid qp;
  qp.rotations = false;
  qp.dimension = static_cast<int>(d);
  qp.sample_count = n;
  qp.quantisation = quantisation;
  Eigen::MatrixXd recon(d, static_cast<Eigen::Index>(n));

  // Coarse samples: closed-loop DPCM.
  const std::size_t stride = std::size_t{1} << quantisation.levels;
  const std::size_t coarse = pyramid_coarse_count(n, quantisation.levels);
  qp.coarse_symbols.resize(coarse * d);
  Eigen::VectorXd previous = Eigen::VectorXd::Zero(d);
  for (std::size_t m = 0; m < coarse; ++m) {
    for (Eigen::Index c = 0; c < d; ++c) {
      const double diff = samples(c, m * stride) - previous[c];
      if (!quantise(diff, quantisation.coarse_step, &qp.coarse_symbols[m * d + c]))
        return symbol_range_error("coarse", m * stride, diff, quantisation.coarse_step);
      previous[c] += qp.coarse_symbols[m * d + c] * quantisation.coarse_step;
    }
    recon.col(m * stride) = previous;
  }

  qp.detail_symbols.resize(quantisation.levels);
  for (int level = 1; level <= quantisation.levels; ++level) {
    if (!level_dropped(quantisation.detail_steps[level - 1]))
      qp.detail_symbols[level - 1].resize(pyramid_detail_count(n, level) * d);
  }
  Status status;
  Eigen::VectorXd prediction(d);
  for_each_odd_sample(n, quantisation.levels,
                      [&](int level, std::size_t position, std::size_t i, const Stencil& st) {
                        predict_vector(recon, st, prediction);
                        const double step = quantisation.detail_steps[level - 1];
                        if (level_dropped(step)) {
                          recon.col(i) = prediction;
                          return;
                        }
                        std::int32_t* symbols = qp.detail_symbols[level - 1].data() + position * d;
                        for (Eigen::Index c = 0; c < d; ++c) {
                          const double detail = samples(c, i) - prediction[c];
                          if (!quantise(detail, step, &symbols[c])) {
                            if (status.ok()) status = symbol_range_error("detail", i, detail, step);
                            symbols[c] = 0;
                          }
                        }
                        if (choose) {
                          choose(level, i, prediction, samples.col(i),
                                 std::span(symbols, static_cast<std::size_t>(d)));
                        }
                        for (Eigen::Index c = 0; c < d; ++c)
                          recon(c, i) = prediction[c] + symbols[c] * step;
                      });
  MOCARC_RETURN_IF_ERROR(status);
  *quantised = std::move(qp);
  if (reconstruction != nullptr) *reconstruction = std::move(recon);
  return Status::success();
}

Status decode(const QuantisedPyramid& qp, Eigen::Ref<Eigen::MatrixXd> out) {
  MOCARC_RETURN_IF_ERROR(check_layout(qp));
  if (qp.rotations)
    return make_error(ErrorCode::kCorrupt, "quantised pyramid: holds rotations, not vectors");
  const Eigen::Index d = qp.dimension;
  const std::size_t n = qp.sample_count;
  if (out.rows() != d || static_cast<std::size_t>(out.cols()) != n)
    return make_error(ErrorCode::kUsage, "pyramid decode: output is " + std::to_string(out.rows()) +
                                             " x " + std::to_string(out.cols()) + ", expected " +
                                             std::to_string(d) + " x " + std::to_string(n));
  const PyramidQuantisation& qz = qp.quantisation;
  const std::size_t stride = std::size_t{1} << qz.levels;
  const std::size_t coarse = pyramid_coarse_count(n, qz.levels);
  Eigen::VectorXd previous = Eigen::VectorXd::Zero(d);
  for (std::size_t m = 0; m < coarse; ++m) {
    for (Eigen::Index c = 0; c < d; ++c)
      previous[c] += qp.coarse_symbols[m * d + c] * qz.coarse_step;
    out.col(m * stride) = previous;
  }
  Eigen::VectorXd prediction(d);
  for_each_odd_sample(
      n, qz.levels, [&](int level, std::size_t position, std::size_t i, const Stencil& st) {
        predict_vector(out, st, prediction);
        const double step = qz.detail_steps[level - 1];
        if (level_dropped(step)) {
          out.col(i) = prediction;
          return;
        }
        const std::int32_t* symbols = qp.detail_symbols[level - 1].data() + position * d;
        for (Eigen::Index c = 0; c < d; ++c) out(c, i) = prediction[c] + symbols[c] * step;
      });
  return Status::success();
}

// --- SO(3) -------------------------------------------------------------------------------------

RotationPyramid decompose(std::span<const Eigen::Quaterniond> samples, int levels) {
  assert(levels >= 0 && levels <= kMaxLevels);
  const std::size_t n = samples.size();
  const std::size_t stride = std::size_t{1} << levels;
  RotationPyramid pyramid;
  pyramid.sample_count = n;
  pyramid.levels = levels;
  const std::size_t coarse = pyramid_coarse_count(n, levels);
  pyramid.coarse.resize(coarse);
  for (std::size_t m = 0; m < coarse; ++m) pyramid.coarse[m] = samples[m * stride];
  pyramid.details.resize(levels);
  for (int level = 1; level <= levels; ++level)
    pyramid.details[level - 1].resize(3, pyramid_detail_count(n, level));
  for_each_odd_sample(
      n, levels, [&](int level, std::size_t position, std::size_t i, const Stencil& st) {
        const Eigen::Quaterniond prediction = predict_rotation(samples.data(), st);
        pyramid.details[level - 1].col(position) = so3_log(prediction.conjugate() * samples[i]);
      });
  return pyramid;
}

void reconstruct(const RotationPyramid& pyramid, std::span<Eigen::Quaterniond> out) {
  const std::size_t n = pyramid.sample_count;
  assert(out.size() == n);
  const std::size_t stride = std::size_t{1} << pyramid.levels;
  for (std::size_t m = 0; m < pyramid.coarse.size(); ++m) out[m * stride] = pyramid.coarse[m];
  for_each_odd_sample(n, pyramid.levels,
                      [&](int level, std::size_t position, std::size_t i, const Stencil& st) {
                        const Eigen::Vector3d detail = pyramid.details[level - 1].col(position);
                        out[i] = (predict_rotation(out.data(), st) * so3_exp(detail)).normalized();
                      });
}

void drop_finest_levels(RotationPyramid& pyramid, int count) {
  for (int l = 0; l < count && l < pyramid.levels; ++l) pyramid.details[l].setZero();
}

Status encode_closed_loop(std::span<const Eigen::Quaterniond> samples,
                          const PyramidQuantisation& quantisation, QuantisedPyramid* quantised,
                          std::vector<Eigen::Quaterniond>* reconstruction) {
  return encode_closed_loop(samples, quantisation, RotationDetailChooser{}, quantised,
                            reconstruction);
}

Status encode_closed_loop(std::span<const Eigen::Quaterniond> samples,
                          const PyramidQuantisation& quantisation,
                          const RotationDetailChooser& choose, QuantisedPyramid* quantised,
                          std::vector<Eigen::Quaterniond>* reconstruction) {
  MOCARC_RETURN_IF_ERROR(quantisation.validate());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (!samples[i].coeffs().allFinite() || samples[i].coeffs().squaredNorm() < 0.25)
      return make_error(ErrorCode::kInvalidInput, "pyramid: rotation sample " + std::to_string(i) +
                                                      " is not a unit quaternion");
  }
  const std::size_t n = samples.size();
  QuantisedPyramid qp;
  qp.rotations = true;
  qp.dimension = 3;
  qp.sample_count = n;
  qp.quantisation = quantisation;
  std::vector<Eigen::Quaterniond> recon(n, Eigen::Quaterniond::Identity());

  const std::size_t stride = std::size_t{1} << quantisation.levels;
  const std::size_t coarse = pyramid_coarse_count(n, quantisation.levels);
  const double coarse_step = quantisation.coarse_step;
  qp.coarse_symbols.resize(coarse * 3);
  Eigen::Quaterniond previous = Eigen::Quaterniond::Identity();
  for (std::size_t m = 0; m < coarse; ++m) {
    const Eigen::Vector3d diff = so3_log(previous.conjugate() * samples[m * stride]);
    std::int32_t* symbols = qp.coarse_symbols.data() + m * 3;
    for (int c = 0; c < 3; ++c)
      if (!quantise(diff[c], coarse_step, &symbols[c]))
        return symbol_range_error("coarse rotation", m * stride, diff[c], coarse_step);
    const Eigen::Vector3d applied(symbols[0] * coarse_step, symbols[1] * coarse_step,
                                  symbols[2] * coarse_step);
    previous = (previous * so3_exp(applied)).normalized();
    recon[m * stride] = previous;
  }

  qp.detail_symbols.resize(quantisation.levels);
  for (int level = 1; level <= quantisation.levels; ++level) {
    if (!level_dropped(quantisation.detail_steps[level - 1]))
      qp.detail_symbols[level - 1].resize(pyramid_detail_count(n, level) * 3);
  }
  Status status;
  for_each_odd_sample(n, quantisation.levels,
                      [&](int level, std::size_t position, std::size_t i, const Stencil& st) {
                        const Eigen::Quaterniond prediction = predict_rotation(recon.data(), st);
                        const double step = quantisation.detail_steps[level - 1];
                        if (level_dropped(step)) {
                          recon[i] = prediction.normalized();
                          return;
                        }
                        const Eigen::Vector3d detail = so3_log(prediction.conjugate() * samples[i]);
                        std::int32_t* symbols = qp.detail_symbols[level - 1].data() + position * 3;
                        for (int c = 0; c < 3; ++c) {
                          if (!quantise(detail[c], step, &symbols[c])) {
                            if (status.ok())
                              status = symbol_range_error("rotation detail", i, detail[c], step);
                            symbols[c] = 0;
                          }
                        }
                        if (choose) choose(level, i, prediction, samples[i], std::span(symbols, 3));
                        const Eigen::Vector3d applied(symbols[0] * step, symbols[1] * step,
                                                      symbols[2] * step);
                        recon[i] = (prediction * so3_exp(applied)).normalized();
                      });
  MOCARC_RETURN_IF_ERROR(status);
  *quantised = std::move(qp);
  if (reconstruction != nullptr) *reconstruction = std::move(recon);
  return Status::success();
}

Status decode(const QuantisedPyramid& qp, std::span<Eigen::Quaterniond> out) {
  MOCARC_RETURN_IF_ERROR(check_layout(qp));
  if (!qp.rotations)
    return make_error(ErrorCode::kCorrupt, "quantised pyramid: holds vectors, not rotations");
  const std::size_t n = qp.sample_count;
  if (out.size() != n)
    return make_error(ErrorCode::kUsage, "pyramid decode: output has " +
                                             std::to_string(out.size()) + " rotations, expected " +
                                             std::to_string(n));
  const PyramidQuantisation& qz = qp.quantisation;
  const std::size_t stride = std::size_t{1} << qz.levels;
  const std::size_t coarse = pyramid_coarse_count(n, qz.levels);
  const double coarse_step = qz.coarse_step;
  Eigen::Quaterniond previous = Eigen::Quaterniond::Identity();
  for (std::size_t m = 0; m < coarse; ++m) {
    const std::int32_t* symbols = qp.coarse_symbols.data() + m * 3;
    const Eigen::Vector3d applied(symbols[0] * coarse_step, symbols[1] * coarse_step,
                                  symbols[2] * coarse_step);
    previous = (previous * so3_exp(applied)).normalized();
    out[m * stride] = previous;
  }
  for_each_odd_sample(
      n, qz.levels, [&](int level, std::size_t position, std::size_t i, const Stencil& st) {
        const Eigen::Quaterniond prediction = predict_rotation(out.data(), st);
        const double step = qz.detail_steps[level - 1];
        if (level_dropped(step)) {
          out[i] = prediction.normalized();
          return;
        }
        const std::int32_t* symbols = qp.detail_symbols[level - 1].data() + position * 3;
        const Eigen::Vector3d applied(symbols[0] * step, symbols[1] * step, symbols[2] * step);
        out[i] = (prediction * so3_exp(applied)).normalized();
      });
  return Status::success();
}

}  // namespace mocarc::math
