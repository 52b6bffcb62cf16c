// The header blob (docs/format.md): the models named by content hash, per segment its
// parameters (codec/pga/params.h), then the clip's Euler anchors.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "codec/codec.h"
#include "codec/pga/layout.h"
#include "codec/pga/params.h"
#include "codec/pga_codec.h"
#include "core/bytes.h"
#include "core/error.h"
#include "motion/euler.h"
#include "motion/skeleton.h"

namespace mocarc::codec::pga {

// The whole clip: its segments in frame order, the models they name, and its Euler anchors.
struct Header {
  std::uint32_t frame_count = 0;
  double frame_time_s = 0.0;
  std::vector<std::string> model_hashes;
  std::vector<Params> segments;
  std::vector<int> components;  // per segment: how many of its model's it uses
  std::vector<motion::EulerAnchor> euler_anchors;
};

// The bytes segment p takes in the header.
std::size_t segment_bytes(const Params& p);

Bytes write_header(const Header& h, const motion::Skeleton& skeleton);

// Reads, checks and attaches the models the header names (dequantised, k components each).
Result<Header> read_header(ByteView blob, std::span<const ModelRef> models,
                           const motion::Skeleton& skeleton, const SkeletonLayout& l,
                           std::size_t total_frames);

// The variant and number of geodesics of the header's first segment (PgaCodec::inspect).
Result<PgaStats> inspect_header(ByteView header);

}  // namespace mocarc::codec::pga
