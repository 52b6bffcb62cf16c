// One trial encoding of a segment at given parameters, decoded as the decoder would decode it
// (Encoder::trial, pga/trial.cpp): what a request asks for, and what comes back.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <vector>

#include "codec/codec.h"
#include "codec/pga/params.h"
#include "motion/clip.h"
#include "motion/metrics.h"

namespace mocarc::codec::pga {

struct DetailChoice;

struct TrialRequest {
  const Params& params;
  // The sections' zstd level; 0 with !want_blocks: no blocks are written, the trial only
  // decodes and measures. At PgaOptions::zstd_level, sections may be context-modelled too.
  int zstd_level = 0;
  bool want_blocks = false;  // keep the blocks (otherwise only their bytes are counted)
  bool keep_base = false;  // keep every frame's rotations before residuals (Trial::base_rotations)
  // Choose the residual symbols of the finest levels frame by frame (pga/detail_choice.h).
  DetailChoice* detail = nullptr;
  // Code each joint's residuals under its parent as decoded (Candidate::compensated).
  bool compensated = false;
};

struct Trial {
  std::vector<EncodedBlock> blocks;
  motion::Clip decoded;
  // When asked for: every frame's local rotations before residuals (frame-major, per joint).
  std::vector<Eigen::Quaterniond> base_rotations;
  motion::ErrorStats stats;  // infinite when a symbol left int32 or the detail choice missed
  std::size_t bytes = 0;
};

}  // namespace mocarc::codec::pga
