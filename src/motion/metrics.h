// Error measures between an original and a decoded clip, as the brief names them: max_err and
// mean_err (Euclidean distance of global joint positions over every point and frame, source
// units) and d, the distortion of Liu & McMillan 2006 used by the paper:
// d = 100 * ||A - A'||_F / ||A - E(A)||_F, A = frames x (3 * points) global positions.
// A meter with a shell distance s > 0 also measures ACL's shell metric (motion/shell.h), which
// is then the metric a tolerance holds (metric_max_err).
#pragma once

#include <cstddef>

#include <vector>

#include "motion/clip.h"
#include "motion/kinematics.h"
#include "motion/skeleton.h"

namespace mocarc::motion {

struct ErrorStats {
  double max_err = 0.0;
  double mean_err = 0.0;
  double d = 0.0;
  std::size_t worst_frame = 0;
  // The metric a tolerance holds: the shell distance (0: joint positions) and the largest error
  // on it, over every point and frame (max_err when shell_distance is 0), and its frame.
  double shell_distance = 0.0;
  double metric_max_err = 0.0;
  std::size_t metric_worst_frame = 0;
};

// The original's global positions, their column means and spread, computed once, so that an
// encoder's rate search can measure many decoded candidates against the same original.
class ErrorMeter {
 public:
  // `shell_distance` (source units, >= 0): 0 measures joint positions only.
  ErrorMeter(const Skeleton& skeleton, const Clip& original, double shell_distance = 0.0);

  // `decoded` has the original's skeleton; frames beyond either clip's end are not compared.
  ErrorStats measure(const Clip& decoded) const;

  int point_count() const { return points_; }
  std::size_t frame_count() const { return frames_; }
  // Global position of point p on frame f of the original.
  const Eigen::Vector3d& position(std::size_t f, int p) const {
    return positions_[f * points_ + p];
  }
  double shell_distance() const { return shell_distance_; }
  // With a shell distance: the three shell points of point p on frame f of the original.
  const Eigen::Vector3d* shell_points(std::size_t f, int p) const {
    return shell_points_.data() + 3 * (f * points_ + p);
  }
  // ||A - E(A)||_F^2, the denominator of d squared.
  double spread() const { return spread_; }
  // RMS distance of the points from their mean positions: the length scale of d.
  double rms_spread() const;

 private:
  ForwardKinematics fk_;
  int points_ = 0;
  std::size_t frames_ = 0;
  std::vector<Eigen::Vector3d> positions_;
  double shell_distance_ = 0.0;
  std::vector<Eigen::Vector3d> shell_points_;  // frame-major, 3 per point, when shell_distance_ > 0
  double spread_ = 0.0;
};

// Both clips must have the same skeleton and frame count.
ErrorStats measure_error(const Skeleton& skeleton, const Clip& original, const Clip& decoded,
                         double shell_distance = 0.0);

}  // namespace mocarc::motion
