#include "search/motion_index.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mocarc::search {

namespace {

// Weights of the descriptor's parts. Positions are in body sizes; the root's motion per sample
// step (0.2 s) is a smaller number for as visible a difference (a walk from a run, a step to the
// side from one back), so it weighs most; the effectors' velocities repeat what the positions'
// sequence shows, and weigh less. Chosen on labelled clips (docs/search.md).
constexpr float kPositionWeight = 1.0f;
constexpr float kVelocityWeight = 0.5f;
constexpr float kRootMotionWeight = 8.0f;
constexpr float kTurnWeight = 1.0f;  // per radian

void descriptors_of(const FeatureSequence& f, std::vector<float>& out) {
  const std::size_t base = out.size();
  out.resize(base + static_cast<std::size_t>(f.samples) * kDescriptorDims);
  float* d = out.data() + base;
  const auto length = [](std::int8_t v) { return static_cast<float>(v * kLengthStep); };
  for (std::int32_t i = 0; i < f.samples; ++i, d += kDescriptorDims) {
    const std::int8_t* v = f.sample(i);
    const std::int8_t* before = f.sample(std::max(0, i - 1));
    const std::int8_t* after = f.sample(std::min(f.samples - 1, i + 1));
    const float span = static_cast<float>(std::min(f.samples - 1, i + 1) - std::max(0, i - 1));
    for (int k = 0; k < kEffectorDims; ++k) {
      d[k] = kPositionWeight * length(v[k]);
      d[kEffectorDims + k] =
          span > 0 ? kVelocityWeight * (length(after[k]) - length(before[k])) / span : 0.0f;
    }
    for (int k = 0; k < 3; ++k) d[2 * kEffectorDims + k] = kRootMotionWeight * length(v[15 + k]);
    d[2 * kEffectorDims + 3] = kTurnWeight * static_cast<float>(v[18] * kHeadingStep);
  }
}

inline float squared_distance(const float* a, const float* b) {
  float sum = 0.0f;
  for (int k = 0; k < kDescriptorDims; ++k) {
    const float d = a[k] - b[k];
    sum += d * d;
  }
  return sum;
}

inline float sample_distance(const float* a, const float* b) {
  return std::sqrt(squared_distance(a, b));
}

// Sum of squared differences of `count` floats, in eight lanes (so that it vectorises without
// reassociation flags).
float window_distance(const float* a, const float* b, std::int32_t count) {
  float lanes[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  std::int32_t i = 0;
  for (; i + 8 <= count; i += 8) {
    for (int k = 0; k < 8; ++k) {
      const float d = a[i + k] - b[i + k];
      lanes[k] += d * d;
    }
  }
  float sum = 0.0f;
  for (; i < count; ++i) sum += (a[i] - b[i]) * (a[i] - b[i]);
  for (float lane : lanes) sum += lane;
  return sum;
}

// The Sakoe-Chiba band of whole-clip DTW: cells at most this far from the diagonal (scaled to
// the two lengths) are visited, enough for one clip to run at half or twice the other's speed
// in places, and long clips cost n x band instead of n x m.
std::int32_t dtw_band(std::int32_t n, std::int32_t m) {
  return std::max<std::int32_t>(16, std::max(n, m) / 8);
}

// A window of a clip, before refinement.
struct Candidate {
  std::size_t clip;
  std::int32_t start;
  float score;
};

}  // namespace

std::array<float, kSummaryDims> summarise(const float* descriptors, std::int32_t samples) {
  std::array<float, kSummaryDims> s{};
  if (samples <= 0) return s;
  for (std::int32_t i = 0; i < samples; ++i)
    for (int k = 0; k < kDescriptorDims; ++k) s[k] += descriptors[i * kDescriptorDims + k];
  for (int k = 0; k < kDescriptorDims; ++k) s[k] /= static_cast<float>(samples);
  for (std::int32_t i = 0; i < samples; ++i) {
    for (int k = 0; k < kDescriptorDims; ++k) {
      const float d = descriptors[i * kDescriptorDims + k] - s[k];
      s[kDescriptorDims + k] += d * d;
    }
  }
  for (int k = 0; k < kDescriptorDims; ++k)
    s[kDescriptorDims + k] = std::sqrt(s[kDescriptorDims + k] / static_cast<float>(samples));
  return s;
}

QuerySequence make_query(const FeatureSequence& features, std::int32_t first_sample,
                         std::int32_t sample_count) {
  std::vector<float> all;
  descriptors_of(features, all);
  first_sample = std::clamp(first_sample, 0, features.samples);
  sample_count = std::clamp(sample_count, 0, features.samples - first_sample);
  QuerySequence q;
  q.samples = sample_count;
  q.descriptors.assign(all.begin() + first_sample * kDescriptorDims,
                       all.begin() + (first_sample + sample_count) * kDescriptorDims);
  return q;
}

void MotionIndex::add(IndexedClip clip, const FeatureSequence& features) {
  clip.first_sample = samples();
  clip.samples = features.samples;
  descriptors_of(features, descriptors_);
  clip.summary = summarise(sample(clip, 0), clip.samples);
  clips_.push_back(std::move(clip));
}

bool MotionIndex::admits(const IndexedClip& c, const MatchFilter& filter) const {
  if (c.samples <= 0 || c.clip_id == filter.exclude_clip) return false;
  if (!filter.only_collection.empty() && c.collection != filter.only_collection) return false;
  return filter.only_skeleton < 0 || c.skeleton_id == filter.only_skeleton;
}

QuerySequence MotionIndex::query_of(std::size_t clip, std::int32_t first_sample,
                                    std::int32_t sample_count) const {
  const IndexedClip& c = clips_[clip];
  first_sample = std::clamp(first_sample, 0, c.samples);
  sample_count = std::clamp(sample_count, 0, c.samples - first_sample);
  QuerySequence q;
  q.samples = sample_count;
  const float* begin = sample(c, first_sample);
  q.descriptors.assign(begin, begin + static_cast<std::ptrdiff_t>(sample_count) * kDescriptorDims);
  return q;
}

double dtw_distance(const float* a, std::int32_t n, const float* b, std::int32_t m,
                    double abandon_above) {
  if (n <= 0 || m <= 0) return std::numeric_limits<double>::infinity();
  // Costs are not negative, so every warping path's cost is at least the smallest cumulative
  // cost of any one row: past the bound, the rest cannot come back under it. The margin keeps a
  // distance equal to the bound (a tie, which the clip order breaks) from rounding away.
  const double abandon_cost = abandon_above * static_cast<double>(n + m) * (1.0 + 1e-6);
  constexpr float kInf = std::numeric_limits<float>::infinity();
  std::vector<float> previous(m, kInf), current(m, kInf);
  const std::int32_t band = dtw_band(n, m);
  for (std::int32_t i = 0; i < n; ++i) {
    const float* ai = a + i * kDescriptorDims;
    const auto diagonal =
        static_cast<std::int32_t>(static_cast<std::int64_t>(i) * (m - 1) / std::max(1, n - 1));
    const std::int32_t from = std::max(0, diagonal - band);
    const std::int32_t to = std::min(m, diagonal + band + 1);
    std::fill(current.begin(), current.end(), kInf);
    for (std::int32_t j = from; j < to; ++j) {
      const float c = sample_distance(ai, b + j * kDescriptorDims);
      float best;
      if (i == 0 && j == 0) {
        best = 0.0f;
      } else {
        best = kInf;
        if (i > 0) best = std::min(best, previous[j]);
        if (j > 0) best = std::min(best, current[j - 1]);
        if (i > 0 && j > 0) best = std::min(best, previous[j - 1]);
      }
      current[j] = c + best;
    }
    const float row_min = *std::min_element(current.begin() + from, current.begin() + to);
    if (static_cast<double>(row_min) > abandon_cost) return std::numeric_limits<double>::infinity();
    std::swap(previous, current);
  }
  return static_cast<double>(previous[m - 1]) / static_cast<double>(n + m);
}

SubsequenceMatch subsequence_dtw(const float* a, std::int32_t n, const float* b, std::int32_t m) {
  SubsequenceMatch out{std::numeric_limits<double>::infinity(), 0, 0};
  if (n <= 0 || m <= 0) return out;
  constexpr float kInf = std::numeric_limits<float>::infinity();
  std::vector<float> previous(m), current(m);
  std::vector<std::int32_t> previous_start(m), current_start(m);
  for (std::int32_t j = 0; j < m; ++j) {  // the match may begin anywhere in b
    previous[j] = sample_distance(a, b + j * kDescriptorDims);
    previous_start[j] = j;
  }
  for (std::int32_t i = 1; i < n; ++i) {
    const float* ai = a + i * kDescriptorDims;
    for (std::int32_t j = 0; j < m; ++j) {
      float best = previous[j];
      std::int32_t start = previous_start[j];
      if (j > 0 && previous[j - 1] <= best) {
        best = previous[j - 1];
        start = previous_start[j - 1];
      }
      if (j > 0 && current[j - 1] < best) {
        best = current[j - 1];
        start = current_start[j - 1];
      }
      current[j] = (best == kInf ? kInf : best) + sample_distance(ai, b + j * kDescriptorDims);
      current_start[j] = start;
    }
    std::swap(previous, current);
    std::swap(previous_start, current_start);
  }
  const auto end = std::min_element(previous.begin(), previous.end()) - previous.begin();
  out.distance = static_cast<double>(previous[end]) / static_cast<double>(n);
  out.first = previous_start[end];
  out.end = static_cast<std::int32_t>(end) + 1;
  return out;
}

std::vector<Match> MotionIndex::match_clips(const QuerySequence& query, std::size_t top,
                                            const MatchFilter& filter) const {
  std::vector<Match> out;
  if (query.samples <= 0 || top == 0) return out;
  const auto summary = summarise(query.descriptors.data(), query.samples);
  std::vector<Candidate> candidates;
  for (std::size_t c = 0; c < clips_.size(); ++c) {
    if (!admits(clips_[c], filter)) continue;
    float d = 0.0f;
    for (int k = 0; k < kSummaryDims; ++k) {
      const float x = summary[k] - clips_[c].summary[k];
      d += x * x;
    }
    candidates.push_back({c, 0, d});
  }
  // The summaries only order the candidates; DTW ranks the closest of them.
  const std::size_t keep = std::min(candidates.size(), std::max<std::size_t>(4 * top, 48));
  std::partial_sort(candidates.begin(), candidates.begin() + static_cast<std::ptrdiff_t>(keep),
                    candidates.end(),
                    [](const Candidate& a, const Candidate& b) { return a.score < b.score; });
  candidates.resize(keep);
  std::sort(candidates.begin(), candidates.end(),
            [](const Candidate& a, const Candidate& b) { return a.score < b.score; });
  // Closest summaries first, so that the `top`-th distance so far (`worst`, a max-heap's front)
  // soon lets DTW give up on candidates that cannot enter the answer. Exact: a candidate is
  // given up on only when its distance is above that of `top` others.
  auto farther = [](double a, double b) { return a < b; };
  std::vector<double> worst;
  for (const Candidate& k : candidates) {
    const IndexedClip& c = clips_[k.clip];
    const double bound =
        worst.size() < top ? std::numeric_limits<double>::infinity() : worst.front();
    const double d =
        dtw_distance(query.descriptors.data(), query.samples, sample(c, 0), c.samples, bound);
    if (d == std::numeric_limits<double>::infinity()) continue;
    out.push_back({k.clip, 0, c.samples, d});
    worst.push_back(d);
    std::push_heap(worst.begin(), worst.end(), farther);
    if (worst.size() > top) {
      std::pop_heap(worst.begin(), worst.end(), farther);
      worst.pop_back();
    }
  }
  std::sort(out.begin(), out.end(), [](const Match& a, const Match& b) {
    return a.distance != b.distance ? a.distance < b.distance : a.clip < b.clip;
  });
  if (out.size() > top) out.resize(top);
  return out;
}

std::vector<Match> MotionIndex::match_ranges(const QuerySequence& query, std::size_t top,
                                             const MatchFilter& filter) const {
  std::vector<Match> out;
  const std::int32_t n = query.samples;
  if (n <= 0 || top == 0) return out;
  const float* q = query.descriptors.data();
  // Candidates: the windows at local minima of the lock-step distance in each clip.
  std::vector<Candidate> candidates;
  std::vector<float> score;
  for (std::size_t c = 0; c < clips_.size(); ++c) {
    const IndexedClip& clip = clips_[c];
    if (!admits(clip, filter)) continue;
    const std::int32_t windows = std::max(1, clip.samples - n + 1);
    const std::int32_t overlap = std::min(n, clip.samples);
    score.assign(windows, 0.0f);
    for (std::int32_t s = 0; s < windows; ++s) {
      // The window's Euclidean distance over all its values: no root per sample, so the
      // inner loop over the packed floats vectorises.
      score[s] = std::sqrt(window_distance(q, sample(clip, s), overlap * kDescriptorDims) /
                           static_cast<float>(overlap));
    }
    for (std::int32_t s = 0; s < windows; ++s) {
      const bool left_ok = s == 0 || score[s] <= score[s - 1];
      const bool right_ok = s + 1 == windows || score[s] < score[s + 1];
      if (left_ok && right_ok) candidates.push_back({c, s, score[s]});
    }
  }
  const std::size_t keep = std::min(candidates.size(), std::max<std::size_t>(4 * top, 48));
  std::partial_sort(candidates.begin(), candidates.begin() + static_cast<std::ptrdiff_t>(keep),
                    candidates.end(), [](const Candidate& a, const Candidate& b) {
                      return a.score != b.score ? a.score < b.score : a.clip < b.clip;
                    });
  candidates.resize(keep);
  // Refinement: subsequence DTW in a margin of half the query's length around each window.
  std::vector<Match> refined;
  for (const Candidate& k : candidates) {
    const IndexedClip& clip = clips_[k.clip];
    const std::int32_t margin = (n + 1) / 2;
    const std::int32_t first = std::max(0, k.start - margin);
    const std::int32_t end = std::min(clip.samples, k.start + n + margin);
    const SubsequenceMatch m = subsequence_dtw(q, n, sample(clip, first), end - first);
    refined.push_back({k.clip, first + m.first, first + m.end, m.distance});
  }
  std::sort(refined.begin(), refined.end(), [](const Match& a, const Match& b) {
    if (a.distance != b.distance) return a.distance < b.distance;
    return a.clip != b.clip ? a.clip < b.clip : a.first_sample < b.first_sample;
  });
  for (const Match& m : refined) {
    const bool overlaps = std::any_of(out.begin(), out.end(), [&](const Match& o) {
      return o.clip == m.clip && m.first_sample < o.end_sample && o.first_sample < m.end_sample;
    });
    if (overlaps) continue;
    out.push_back(m);
    if (out.size() == top) break;
  }
  return out;
}

}  // namespace mocarc::search
