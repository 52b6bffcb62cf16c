#include "codec/pga/params.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "codec/pga/format.h"

namespace mocarc::codec::pga {

double eighth_octaves(int e) {
  static constexpr double kEighth[8] = {1.0,
                                        1.0905077326652576592,
                                        1.1892071150027210667,
                                        1.2968395546510096659,
                                        1.4142135623730950488,
                                        1.5422108254079408236,
                                        1.6817928305074290861,
                                        1.8340080864093424635};
  return std::ldexp(kEighth[e & 7], e >> 3);
}

double residual_step(double base, int exponent) { return stored(base * eighth_octaves(exponent)); }

void set_residual_grid(Params& p, double base, std::vector<int> exponents) {
  p.residual_base = stored(base);
  p.residual_exponents = std::move(exponents);
  p.residual_steps.clear();
  for (int e : p.residual_exponents) p.residual_steps.push_back(residual_step(p.residual_base, e));
}

void snap_residual_steps(Params& p, const std::vector<double>& joint_steps) {
  double base = std::numeric_limits<double>::infinity();
  for (double step : joint_steps) base = std::min(base, step);
  if (!std::isfinite(base) || base <= 0.0) base = 1.0;
  base = stored(base);
  std::vector<int> exponents;
  for (double step : joint_steps) {
    const double e = std::isfinite(step) ? std::floor(8.0 * std::log2(step / base) + 1e-9) : 0.0;
    const int clamped =
        static_cast<int>(std::clamp(e, 0.0, static_cast<double>(kMaxResidualExponent)));
    exponents.insert(exponents.end(), 3, clamped);
  }
  set_residual_grid(p, base, std::move(exponents));
}

void set_model(Params& p, QuantisedPoseModel q, const std::vector<int>& governed) {
  p.model = q.dequantise(governed);
  p.quantised = std::move(q);
}

std::size_t moving_count(const Params& p) {
  return static_cast<std::size_t>(std::count(p.slot_moving.begin(), p.slot_moving.end(), 1));
}

}  // namespace mocarc::codec::pga
