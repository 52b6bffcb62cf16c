// Search by example over pose features (search/pose_features.h), brute force over packed float
// descriptors: a candidate stage, then dynamic time warping (DTW) on the candidates, so that a
// faster or slower performance of the same motion still matches (docs/search.md).
//   whole clip: candidates by the distance of per-clip summaries (mean and spread of each
//     descriptor value), refined by DTW of the whole sequences, normalised by n + m;
//   a range: every window of the query's length in every clip is a candidate, ranked by
//     lock-step distance; the best windows are refined by subsequence DTW (open begin and end)
//     in a margin around them, normalised by the query's length.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "search/pose_features.h"

namespace mocarc::search {

// Per sample: the quantised values as numbers, the effectors' velocities (central
// differences), the root's motion, each weighted (motion_index.cpp).
inline constexpr int kDescriptorDims = kEffectorDims * 2 + 4;
inline constexpr int kSummaryDims = kDescriptorDims * 2;

struct IndexedClip {
  std::int64_t clip_id = 0;
  std::int64_t skeleton_id = 0;
  std::string collection;
  std::string name;
  double frame_time_s = 0.0;
  std::int64_t frames = 0;
  std::int64_t first_sample = 0;  // into the packed descriptors
  std::int32_t samples = 0;
  std::array<float, kSummaryDims> summary{};
};

// A query: the descriptors of its samples.
struct QuerySequence {
  std::vector<float> descriptors;  // samples x kDescriptorDims
  std::int32_t samples = 0;
};
QuerySequence make_query(const FeatureSequence& features, std::int32_t first_sample,
                         std::int32_t sample_count);

// Which clips a query may match.
struct MatchFilter {
  std::int64_t exclude_clip = -1;   // the query's own clip, unless it is asked for
  std::int64_t only_skeleton = -1;  // --same-skeleton
  std::string only_collection;      // --collection; empty: every collection
};

struct Match {
  std::size_t clip = 0;  // index into MotionIndex::clips()
  std::int32_t first_sample = 0;
  std::int32_t end_sample = 0;  // exclusive
  double distance = 0.0;
};

class MotionIndex {
 public:
  void add(IndexedClip clip, const FeatureSequence& features);
  const std::vector<IndexedClip>& clips() const { return clips_; }
  std::int64_t samples() const {
    return static_cast<std::int64_t>(descriptors_.size()) / kDescriptorDims;
  }

  // Samples [first, first + count) of an indexed clip as a query: what make_query gives from the
  // features the clip was added with.
  QuerySequence query_of(std::size_t clip, std::int32_t first_sample,
                         std::int32_t sample_count) const;
  bool admits(const IndexedClip& c, const MatchFilter& filter) const;

  // The `top` whole clips closest to `query`, best first.
  std::vector<Match> match_clips(const QuerySequence& query, std::size_t top,
                                 const MatchFilter& filter) const;
  // The `top` ranges closest to `query`, best first; ranges of one clip do not overlap.
  std::vector<Match> match_ranges(const QuerySequence& query, std::size_t top,
                                  const MatchFilter& filter) const;

 private:
  const float* sample(const IndexedClip& c, std::int32_t i) const {
    return descriptors_.data() + (c.first_sample + i) * kDescriptorDims;
  }
  std::vector<IndexedClip> clips_;
  std::vector<float> descriptors_;  // every clip's samples, packed
};

// The summary of a descriptor sequence (per value: mean, then standard deviation).
std::array<float, kSummaryDims> summarise(const float* descriptors, std::int32_t samples);

// DTW of a (n samples) against b (m samples), Euclidean sample distance, divided by n + m, in a
// band around the diagonal (motion_index.cpp). Infinity as soon as the distance is sure to be
// above `abandon_above` (early abandoning; the answer is otherwise the same).
double dtw_distance(const float* a, std::int32_t n, const float* b, std::int32_t m,
                    double abandon_above = std::numeric_limits<double>::infinity());
// Subsequence DTW: the best match of all of a (n samples) to any run of b (m samples), its
// cost divided by n, and where the run lies in b ([first, end)).
struct SubsequenceMatch {
  double distance = 0.0;
  std::int32_t first = 0;
  std::int32_t end = 0;
};
SubsequenceMatch subsequence_dtw(const float* a, std::int32_t n, const float* b, std::int32_t m);

}  // namespace mocarc::search
