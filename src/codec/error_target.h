// What an encoder must meet: a maximum global joint-position error on every frame (tolerance,
// in the source's length units) or a distortion d per clip (the paper's metric).
#pragma once

#include <string>

#include "core/error.h"

namespace mocarc::codec {

enum class ErrorTargetKind { kTolerance, kDistortion };

struct ErrorTarget {
  ErrorTargetKind kind = ErrorTargetKind::kTolerance;
  double value = 0.01;  // source units for a tolerance, percent for d

  Status validate() const;
  std::string describe() const;  // "tolerance 0.01" or "d 5"
  const char* kind_name() const {
    return kind == ErrorTargetKind::kTolerance ? "tolerance" : "distortion";
  }
};

}  // namespace mocarc::codec
