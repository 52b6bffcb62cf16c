// Finding a clip's length unit from its skeleton's size, for sources that declare none (BVH
// carries no unit). The figure is taken to be a human: its size is the largest extent of its
// joints (the root's own point aside) and End Sites, in the rest pose and over the first frames,
// and the unit is the one that makes that size nearest to a typical human's (kTypicalHumanCm). A
// size that no unit makes a plausible human (kPlausibleHumanCm) detects nothing: the clip keeps its
// source units. docs/usage.md has the table of sizes and units.
#pragma once

#include <string>

#include "motion/clip.h"
#include "motion/skeleton.h"

namespace mocarc::service {

// The size the units are judged by, in centimetres: a standing adult's height, or arm span in a
// T-pose, measured between joints and End Sites (the End Sites of the head and toes fall a little
// inside the body's outline).
inline constexpr double kTypicalHumanCm = 170.0;
inline constexpr double kPlausibleHumanCm[2] = {80.0, 280.0};
// Frames from the start whose extents are measured (their median counts, not a single pose).
inline constexpr std::size_t kSizeFrames = 30;

struct UnitGuess {
  std::string unit;      // "m", "cmu", "in", "cm", "mm", or "" when the size is implausible
  double size = 0.0;     // the skeleton's size, in source units
  double size_cm = 0.0;  // `size` in centimetres under the nearest unit (also when implausible)
  std::string nearest;   // the nearest unit, also when implausible
};

// The largest extent of the points (joints but the root, and End Sites) in the rest pose (every
// rotation the identity, every translation the rest offset), and the median over the first
// kSizeFrames frames of each frame's largest extent: whichever is larger. In source units.
double skeleton_size(const motion::Skeleton& skeleton, const motion::Clip& clip);

// The unit for a size in source units.
UnitGuess units_for_size(double size);

UnitGuess detect_units(const motion::Skeleton& skeleton, const motion::Clip& clip);

}  // namespace mocarc::service
