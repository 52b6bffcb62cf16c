// For the codec tests: how the sections of PGA blocks are coded.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <cstdint>

#include "codec/pga_codec.h"
#include "core/blob.h"
#include "core/bytes.h"

namespace mocarc::test {

// Adds to modes[m] the number of sections of `block` (a framed block blob) coded in mode m (0 raw,
// 1 zstd, 2 modelled, 3 corrupt); a test failure if it does not parse.
inline void count_section_modes(ByteView block, std::array<int, 4>& modes) {
  using namespace mocarc::codec;
  auto opened = open_blob(block, BlobKind::kPgaBlock, kPgaFormatVersion, "test");
  ASSERT_TRUE(opened.ok());
  ASSERT_EQ(opened->format_version, kPgaFormatVersion);
  ByteReader r(opened->payload, "test");
  std::uint64_t first = 0, count = 0;
  std::uint8_t mask = 0;
  ASSERT_TRUE(r.varint(first) && r.varint(count) && r.u8(mask));
  for (int id = 0; id < 8; ++id) {
    if (!(mask & (1u << id))) continue;
    std::uint64_t head = 0;
    ByteView body;
    ASSERT_TRUE(r.varint(head) && r.bytes(head >> 2, body));
    ++modes[head & 3];
  }
  EXPECT_TRUE(r.at_end());
}

}  // namespace mocarc::test
