// What an encoder must meet: a maximum error on every frame (tolerance, in the source's length
// units) or a distortion d per clip (the paper's metric), or both. A tolerance holds on joint and
// End Site positions, or with a shell distance on ACL's shell metric (motion/shell.h).
#pragma once

#include <string>

#include "core/error.h"
#include "motion/metrics.h"

namespace mocarc::codec {

enum class ErrorTargetKind { kTolerance, kDistortion };

struct ErrorTarget {
  ErrorTargetKind kind = ErrorTargetKind::kTolerance;
  double value = 0.01;  // source units for a tolerance, percent for d
  // The metric of the tolerance: ACL's shell at this distance (source units), or joint
  // positions at 0.
  double shell_distance = 0.0;
  // With a distortion target: also this tolerance on every frame (0: none).
  double tolerance_cap = 0.0;

  Status validate() const;
  // "tolerance 0.01", "tolerance 0.01 shell 3", "d 5", "d 5 and tolerance 1 shell 3"
  std::string describe() const;
  // The tolerance every frame must meet (0: none, a distortion target alone).
  double frame_tolerance() const {
    return kind == ErrorTargetKind::kTolerance ? value : tolerance_cap;
  }
  // Whether measured stats (of a meter at shell_distance) meet every part of the target.
  bool met_by(const motion::ErrorStats& s) const {
    const double t = frame_tolerance();
    const bool frames_ok = t <= 0.0 || s.metric_max_err <= t;
    return kind == ErrorTargetKind::kTolerance ? frames_ok : frames_ok && s.d <= value;
  }
  const char* kind_name() const {
    return kind == ErrorTargetKind::kTolerance ? "tolerance" : "distortion";
  }
};

}  // namespace mocarc::codec
