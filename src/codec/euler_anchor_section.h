// The Euler anchors of a clip (motion/euler_anchor.h) as a section of a codec's header, which
// every range read loads: a count, then per anchor the frames since the one before, the joint
// (after the one before on the same frame) and a zigzag varint per rotation channel of the joint,
// its reference angle in steps of motion::kAnchorStepDegrees (docs/format.md, "Euler anchors").
#pragma once

#include <span>
#include <string_view>
#include <vector>

#include "core/bytes.h"
#include "core/error.h"
#include "motion/euler_anchor.h"
#include "motion/skeleton.h"

namespace mocarc::codec {

// kInvalidInput when the anchors are out of order or do not fit the skeleton and frame count.
Status check_euler_anchors(const motion::Skeleton& skeleton, std::size_t frames,
                           std::span<const motion::EulerAnchor> anchors, std::string_view who);

void write_euler_anchors(ByteWriter& w, const motion::Skeleton& skeleton,
                         std::span<const motion::EulerAnchor> anchors);

// The bytes write_euler_anchors writes.
std::size_t euler_anchors_bytes(const motion::Skeleton& skeleton,
                                std::span<const motion::EulerAnchor> anchors);

// kCorrupt, saying where, for anything write_euler_anchors could not have written.
Result<std::vector<motion::EulerAnchor>> read_euler_anchors(ByteReader& r,
                                                            const motion::Skeleton& skeleton,
                                                            std::size_t frames,
                                                            std::string_view where);

}  // namespace mocarc::codec
