// Cutting a long clip into segments at behaviour changes, so that each segment's poses lie near
// one low-dimensional subspace (a pose model serves it well, and similar segments of other clips
// can share that model). After the PCA method of Barbic et al. 2004, "Segmenting motion capture
// data into distinct behaviors": a subspace that keeps `explained` of the variance is fitted to
// the current segment; where new poses stop fitting it (their projection error rises above the
// segment's by `sigmas` standard deviations for `persist_seconds`), a boundary is placed,
// snapped to the slowest frame nearby. docs/codec.md gives the details.
#pragma once

#include <cstddef>
#include <vector>

#include "motion/clip.h"
#include "motion/skeleton.h"

namespace mocarc::codec {

struct FrameSpan {
  std::size_t first = 0;
  std::size_t count = 0;
};

struct SegmentationOptions {
  double min_seconds = 10.0;   // a segment pays a header and maybe a model: none shorter
  double max_seconds = 120.0;  // none longer
  double sample_hz = 15.0;     // poses are analysed at this rate
  double explained = 0.9;      // the subspace's share of the variance (Barbic et al. use 0.9)
  double sigmas = 3.0;
  double persist_seconds = 0.5;
  double snap_seconds = 0.5;  // a boundary moves to the slowest frame within this distance
};

// Consecutive spans covering every frame of the clip once (one span for a short clip, none for
// an empty one).
std::vector<FrameSpan> segment_motion(const motion::Skeleton& skeleton, const motion::Clip& clip,
                                      const SegmentationOptions& options);

}  // namespace mocarc::codec
