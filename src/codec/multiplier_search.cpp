#include "codec/multiplier_search.h"

#include <cmath>

namespace mocarc::codec {

std::optional<double> search_multiplier(const MultiplierSchedule& schedule,
                                        const std::function<bool(double)>& passes) {
  double lo = 1.0;
  double hi = 0.0;  // the smallest multiplier seen to miss; 0: none yet
  if (passes(lo)) {
    for (int i = 0; i < schedule.max_doublings && hi == 0.0; ++i) {
      if (passes(lo * 2.0)) {
        lo *= 2.0;
      } else {
        hi = lo * 2.0;
      }
    }
  } else {
    int halvings = 0;
    do {
      if (++halvings > schedule.max_halvings) return std::nullopt;
      hi = lo;
      lo /= 2.0;
    } while (!passes(lo));
    if (!schedule.bisect_after_halving) return lo;
  }
  for (int i = 0; i < schedule.bisections && hi > 0.0; ++i) {
    const double mid = std::sqrt(lo * hi);
    if (passes(mid)) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return lo;
}

}  // namespace mocarc::codec
