#include "codec/error_target.h"

#include <charconv>
#include <cmath>

namespace mocarc::codec {

namespace {

// Shortest text that reads back as the same double ("0.01", "5", "1e-05").
std::string shortest(double value) {
  char text[32];
  const auto [end, ec] = std::to_chars(text, text + sizeof(text), value);
  return ec == std::errc() ? std::string(text, end) : std::string("?");
}

}  // namespace

Status ErrorTarget::validate() const {
  if (kind != ErrorTargetKind::kTolerance && kind != ErrorTargetKind::kDistortion) {
    return make_error(ErrorCode::kUsage,
                      "error target: unknown kind " + std::to_string(static_cast<int>(kind)));
  }
  if (!std::isfinite(value) || value <= 0.0) {
    return make_error(ErrorCode::kUsage, std::string(kind_name()) +
                                             " must be a finite number greater than 0, got " +
                                             shortest(value));
  }
  // d is a percentage of the motion's spread: 100 already means "as far off as a still pose".
  if (kind == ErrorTargetKind::kDistortion && value > 100.0) {
    return make_error(ErrorCode::kUsage,
                      "distortion must be at most 100 (percent), got " + shortest(value));
  }
  if (!std::isfinite(shell_distance) || shell_distance < 0.0) {
    return make_error(ErrorCode::kUsage, "shell distance must be a finite number >= 0, got " +
                                             shortest(shell_distance));
  }
  if (!std::isfinite(tolerance_cap) || tolerance_cap < 0.0 ||
      (tolerance_cap > 0.0 && kind != ErrorTargetKind::kDistortion)) {
    return make_error(ErrorCode::kUsage,
                      "a tolerance beside a target distortion must be a finite number > 0, got " +
                          shortest(tolerance_cap));
  }
  return Status::success();
}

std::string ErrorTarget::describe() const {
  const auto tolerance = [&](double t) {
    return "tolerance " + shortest(t) +
           (shell_distance > 0.0 ? " shell " + shortest(shell_distance) : std::string());
  };
  if (kind == ErrorTargetKind::kTolerance) return tolerance(value);
  return "d " + shortest(value) + (tolerance_cap > 0.0 ? " and " + tolerance(tolerance_cap) : "");
}

}  // namespace mocarc::codec
