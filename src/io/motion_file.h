// What a reader produces from a source file: the skeleton, the clip, and what the source was.
#pragma once

#include <cstddef>
#include <string>

#include "motion/clip.h"
#include "motion/skeleton.h"

namespace mocarc::io {

struct MotionFile {
  motion::Skeleton skeleton;
  motion::Clip clip;
  std::string format;            // "bvh" or "asf-amc"
  int source_channel_count = 0;  // channels per frame in the source file (raw_f32_bytes basis)
};

// Caps on what a reader accepts, so that hostile input cannot demand huge work or memory.
struct ReadLimits {
  static constexpr std::size_t kMaxFrames = 10'000'000;
  static constexpr std::size_t kMaxValues = 1'000'000'000;  // frames x channels
  static constexpr std::size_t kMaxFileBytes = std::size_t{4} << 30;
  static constexpr double kMaxAbsValue = 1e9;  // any channel value, offset or angle
};

}  // namespace mocarc::io
