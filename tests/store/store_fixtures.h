// Small skeletons and blobs built in code for the store tests.
#pragma once

#include <cstdint>
#include <string>

#include "core/blob.h"
#include "motion/skeleton.h"

namespace mocarc::store::testing {

// A chain of `joints` joints; `stretch` changes the offsets, so a different definition.
inline motion::Skeleton chain_skeleton(int joints, double stretch = 1.0) {
  using motion::ChannelType;
  motion::Skeleton s;
  for (int i = 0; i < joints; ++i) {
    motion::Joint j;
    j.name = "joint" + std::to_string(i);
    j.parent = i - 1;
    j.offset = Eigen::Vector3d(0.0, stretch * i, 0.5);
    if (i == 0) {
      j.channels = {ChannelType::kXposition, ChannelType::kYposition, ChannelType::kZposition};
    }
    j.channels.insert(j.channels.end(),
                      {ChannelType::kZrotation, ChannelType::kYrotation, ChannelType::kXrotation});
    s.joints.push_back(j);
  }
  s.joints.back().end_site = Eigen::Vector3d(0.0, 1.0, 0.0);
  return s;
}

// A framed blob of `size` payload bytes that differ with `seed`.
inline Bytes framed(BlobKind kind, std::size_t size, std::uint8_t seed) {
  Bytes payload(size);
  for (std::size_t i = 0; i < size; ++i) payload[i] = static_cast<std::uint8_t>(seed + 7 * i);
  return frame_blob(kind, 1, payload);
}

}  // namespace mocarc::store::testing
