#include "motion/metrics.h"

#include <cmath>
#include <limits>
#include <vector>

#include "motion/kinematics.h"

namespace mocarc::motion {

ErrorStats measure_error(const Skeleton& skeleton, const Clip& original, const Clip& decoded) {
  ErrorStats stats;
  const std::size_t frames = std::min(original.frame_count, decoded.frame_count);
  if (frames == 0) return stats;
  const ForwardKinematics fk(skeleton);
  const std::size_t points = fk.point_count();
  // A is kept whole: the spread ||A - E(A)||_F is then computed about the column means in a
  // second pass, which avoids the cancellation of sum(x^2) - n mean^2 for far-from-origin data.
  const std::vector<Eigen::Vector3d> a = fk.all_positions(original.slice(0, frames));
  std::vector<Eigen::Vector3d> b(points);
  std::vector<Eigen::Vector3d> mean(points, Eigen::Vector3d::Zero());
  double diff_sq = 0.0, err_sum = 0.0;
  for (std::size_t f = 0; f < frames; ++f) {
    fk.positions(decoded, f, b.data());
    const Eigen::Vector3d* af = a.data() + f * points;
    for (std::size_t p = 0; p < points; ++p) {
      const double e2 = (af[p] - b[p]).squaredNorm();
      const double e = std::sqrt(e2);
      diff_sq += e2;
      err_sum += e;
      if (e > stats.max_err) {
        stats.max_err = e;
        stats.worst_frame = f;
      }
      mean[p] += af[p];
    }
  }
  for (Eigen::Vector3d& m : mean) m /= static_cast<double>(frames);
  double spread = 0.0;
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t p = 0; p < points; ++p) spread += (a[f * points + p] - mean[p]).squaredNorm();
  }
  stats.mean_err = err_sum / (static_cast<double>(frames) * points);
  if (spread > 0.0) {
    stats.d = 100.0 * std::sqrt(diff_sq / spread);
  } else {
    stats.d = diff_sq > 0.0 ? std::numeric_limits<double>::infinity() : 0.0;
  }
  return stats;
}

}  // namespace mocarc::motion
