#include "motion/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace mocarc::motion {

ErrorMeter::ErrorMeter(const Skeleton& skeleton, const Clip& original)
    : fk_(skeleton),
      points_(fk_.point_count()),
      frames_(original.frame_count),
      positions_(fk_.all_positions(original)) {
  // The spread about the column means, in a second pass: sum(x^2) - n mean^2 would cancel for
  // data far from the origin.
  std::vector<Eigen::Vector3d> mean(points_, Eigen::Vector3d::Zero());
  for (std::size_t f = 0; f < frames_; ++f) {
    for (int p = 0; p < points_; ++p) mean[p] += position(f, p);
  }
  for (Eigen::Vector3d& m : mean) m /= std::max<double>(1.0, static_cast<double>(frames_));
  for (std::size_t f = 0; f < frames_; ++f) {
    for (int p = 0; p < points_; ++p) spread_ += (position(f, p) - mean[p]).squaredNorm();
  }
}

double ErrorMeter::rms_spread() const {
  return std::sqrt(spread_ / std::max<double>(1.0, static_cast<double>(frames_) * points_));
}

ErrorStats ErrorMeter::measure(const Clip& decoded) const {
  ErrorStats stats;
  const std::size_t frames = std::min(frames_, decoded.frame_count);
  if (frames == 0) return stats;
  std::vector<Eigen::Vector3d> b(points_);
  double diff_sq = 0.0, err_sum = 0.0;
  for (std::size_t f = 0; f < frames; ++f) {
    fk_.positions(decoded, f, b.data());
    for (int p = 0; p < points_; ++p) {
      const double e2 = (position(f, p) - b[p]).squaredNorm();
      const double e = std::sqrt(e2);
      diff_sq += e2;
      err_sum += e;
      if (e > stats.max_err) {
        stats.max_err = e;
        stats.worst_frame = f;
      }
    }
  }
  stats.mean_err = err_sum / (static_cast<double>(frames) * points_);
  if (spread_ > 0.0) {
    stats.d = 100.0 * std::sqrt(diff_sq / spread_);
  } else {
    stats.d = diff_sq > 0.0 ? std::numeric_limits<double>::infinity() : 0.0;
  }
  return stats;
}

ErrorStats measure_error(const Skeleton& skeleton, const Clip& original, const Clip& decoded) {
  const std::size_t frames = std::min(original.frame_count, decoded.frame_count);
  if (frames == original.frame_count) return ErrorMeter(skeleton, original).measure(decoded);
  return ErrorMeter(skeleton, original.slice(0, frames)).measure(decoded);
}

}  // namespace mocarc::motion
