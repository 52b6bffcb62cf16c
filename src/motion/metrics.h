// Error measures between an original and a decoded clip, as the brief names them: max_err and
// mean_err (Euclidean distance of global joint positions over every point and frame, source
// units) and d, the distortion of Liu & McMillan 2006 used by the paper:
// d = 100 * ||A - A'||_F / ||A - E(A)||_F, A = frames x (3 * points) global positions.
#pragma once

#include <cstddef>

#include "motion/clip.h"
#include "motion/skeleton.h"

namespace mocarc::motion {

struct ErrorStats {
  double max_err = 0.0;
  double mean_err = 0.0;
  double d = 0.0;
  std::size_t worst_frame = 0;
};

// Both clips must have the same skeleton and frame count.
ErrorStats measure_error(const Skeleton& skeleton, const Clip& original, const Clip& decoded);

}  // namespace mocarc::motion
