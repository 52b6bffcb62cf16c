// The streams of a segment's blocks: which it has, and how many symbols each holds.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "codec/pga/layout.h"
#include "codec/pga/params.h"

namespace mocarc::codec::pga {

enum StreamId : std::uint8_t {
  kRoot = 0,
  kCoefficients = 1,
  kEndJoints = 2,
  kTranslations = 3,
  kResiduals = 4
};
inline constexpr const char* kStreamNames[] = {"root", "coefficients", "end_joints", "translations",
                                               "residuals"};
inline constexpr int kStreamKinds = 5;

struct StreamLayout {
  StreamId id;
  int dimension;  // of the R^d pyramid (the root stream also holds an SO(3) pyramid)
};

std::vector<StreamLayout> streams_of(const Params& p, const SkeletonLayout& l);

// Bit `id` per stream the block holds.
std::uint8_t stream_mask(const std::vector<StreamLayout>& streams);

std::size_t stream_symbol_count(const StreamLayout& s, std::size_t n, int dropped);

}  // namespace mocarc::codec::pga
