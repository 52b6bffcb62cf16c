// `mocarc bench`: encode and decode files in memory with one codec on one thread, and measure
// size, error and speed per clip, as the brief's figures need them. Nothing is stored.
#pragma once

#include <string>
#include <vector>

#include "service/units.h"

namespace mocarc::service {

struct BenchOptions {
  TargetSpec target = default_target();
  std::string units;
  std::string codec = "pga";
  // For the pga codec: "auto" (the encoder chooses), "coefficients" or "ik" (the paper's
  // decoding by inverse kinematics).
  std::string pga_variant = "auto";
};

struct BenchClip {
  std::string name;
  std::string variant;  // the codec's own description of what it chose, if any
  std::int64_t frames = 0;
  double fps = 0.0;
  std::int64_t raw_f32_bytes = 0;
  std::int64_t stored_bytes = 0;  // header + blocks (the skeleton and row metadata excluded)
  double ratio = 0.0, d = 0.0, max_err = 0.0, mean_err = 0.0;
  // The metric the tolerance held (shell distance in source units, 0: joint positions) and the
  // largest error on it; in centimetres too where the units are known (else negative).
  double shell_distance = 0.0, metric_max_err = 0.0;
  double shell_distance_cm = -1.0, metric_max_err_cm = -1.0;
  double encode_us_per_frame = 0.0, decode_us_per_frame = 0.0;
  std::string error;  // set when the file failed
};

struct BenchSummary {
  std::vector<BenchClip> clips;
  BenchClip total;  // sums; d and errors are the worst clip's, speeds over all frames
};

BenchSummary run_bench(const std::vector<std::string>& paths, const BenchOptions& options);

}  // namespace mocarc::service
