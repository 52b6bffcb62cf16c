// Error measures between an original and a decoded clip, as the brief names them: max_err and
// mean_err (Euclidean distance of global joint positions over every point and frame, source
// units) and d, the distortion of Liu & McMillan 2006 used by the paper:
// d = 100 * ||A - A'||_F / ||A - E(A)||_F, A = frames x (3 * points) global positions.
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
};

// The original's global positions, their column means and spread, computed once, so that an
// encoder's rate search can measure many decoded candidates against the same original.
class ErrorMeter {
 public:
  ErrorMeter(const Skeleton& skeleton, const Clip& original);

  // `decoded` has the original's skeleton; frames beyond either clip's end are not compared.
  ErrorStats measure(const Clip& decoded) const;

  int point_count() const { return points_; }
  std::size_t frame_count() const { return frames_; }
  // Global position of point p on frame f of the original.
  const Eigen::Vector3d& position(std::size_t f, int p) const {
    return positions_[f * points_ + p];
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
  double spread_ = 0.0;
};

// Both clips must have the same skeleton and frame count.
ErrorStats measure_error(const Skeleton& skeleton, const Clip& original, const Clip& decoded);

}  // namespace mocarc::motion
