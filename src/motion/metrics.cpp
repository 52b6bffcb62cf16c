#include "motion/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "motion/shell.h"

namespace mocarc::motion {

ErrorMeter::ErrorMeter(const Skeleton& skeleton, const Clip& original, double shell_distance)
    : fk_(skeleton),
      points_(fk_.point_count()),
      frames_(original.frame_count),
      positions_(fk_.all_positions(original)),
      shell_distance_(shell_distance > 0.0 ? shell_distance : 0.0) {
  if (shell_distance_ > 0.0) {
    shell_points_.resize(3 * frames_ * points_);
    std::vector<Eigen::Vector3d> x(points_);
    for (std::size_t f = 0; f < frames_; ++f) {
      fk_.positions(original, f, x.data());
      for (int p = 0; p < points_; ++p) {
        motion::shell_points(x[p], fk_.point_rotation(p), shell_distance_,
                             shell_points_.data() + 3 * (f * points_ + p));
      }
    }
  }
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
  stats.shell_distance = shell_distance_;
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
      if (shell_distance_ > 0.0) {
        const double es =
            shell_error(shell_points(f, p), b[p], fk_.point_rotation(p), shell_distance_);
        if (es > stats.metric_max_err) {
          stats.metric_max_err = es;
          stats.metric_worst_frame = f;
        }
      }
    }
  }
  if (shell_distance_ == 0.0) {
    stats.metric_max_err = stats.max_err;
    stats.metric_worst_frame = stats.worst_frame;
  }
  stats.mean_err = err_sum / (static_cast<double>(frames) * points_);
  if (spread_ > 0.0) {
    stats.d = 100.0 * std::sqrt(diff_sq / spread_);
  } else {
    stats.d = diff_sq > 0.0 ? std::numeric_limits<double>::infinity() : 0.0;
  }
  return stats;
}

ErrorStats measure_error(const Skeleton& skeleton, const Clip& original, const Clip& decoded,
                         double shell_distance) {
  const std::size_t frames = std::min(original.frame_count, decoded.frame_count);
  if (frames == original.frame_count)
    return ErrorMeter(skeleton, original, shell_distance).measure(decoded);
  return ErrorMeter(skeleton, original.slice(0, frames), shell_distance).measure(decoded);
}

}  // namespace mocarc::motion
