// The state of the detail choice (pga/detail_choice.cpp, docs/codec.md, Rate control): the
// residual symbols of a trial's finest levels, chosen frame by frame in decoding order.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "motion/error_probe.h"

namespace mocarc::codec::pga {

// How far past the tolerance the root's choice may take a frame (DetailChoice::root_slack); the
// residuals' repair brings it back (docs/codec.md, Design decisions: The root's slack).
inline constexpr double kRootSlack = 1.1;

// `probe` starts with the decoded segment as rounded and follows the choices, and a frame's
// symbols move towards 0 where its points stay within `tolerance`.
struct DetailChoice {
  motion::ErrorProbe probe;
  double tolerance = 0.0;
  int levels = 0;
  int rounds = 1;  // of moves towards 0 per frame, at most (zero_rounds)
  // The root's symbols are chosen first, against tolerance * root_slack: the residuals' repair,
  // chosen next, brings a frame the root took past the tolerance back within it.
  double root_slack = 1.0;
  bool missed = false;                        // a frame stays past the tolerance: the trial fails
  std::vector<Eigen::Quaterniond> rotations;  // scratch: one per governed joint
  // Scratch of the compensated choice: a frame's local and global rotations (one per joint)
  // and its residual symbols, as kept and as tried.
  struct FrameState {
    std::vector<Eigen::Quaterniond> local, global;
    std::vector<std::int32_t> symbols;
  };
  FrameState kept, tried;
};

}  // namespace mocarc::codec::pga
