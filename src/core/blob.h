// Framing of every stored blob: magic "MCAB", format version, kind, payload size and an XXH3-64
// checksum of the payload. Opening a blob checks all of them before a decoder sees a byte.
#pragma once

#include <cstdint>

#include "core/bytes.h"
#include "core/error.h"

namespace mocarc {

inline constexpr std::size_t kBlobHeaderBytes = 4 + 2 + 2 + 4 + 8;

// Blob kinds are pinned forever: never renumber.
enum class BlobKind : std::uint16_t {
  kSkeleton = 1,
  kReferenceHeader = 2,
  kReferenceBlock = 3,
  kPgaHeader = 4,
  kPgaBlock = 5,
  kPoseModel = 6,
  kSearchFeatures = 7,  // search/pose_features.h
};

Bytes frame_blob(BlobKind kind, std::uint16_t format_version, ByteView payload);

struct OpenedBlob {
  std::uint16_t format_version = 0;
  ByteView payload;
};

// Checks magic, kind, size and checksum; versions above `max_version` are rejected.
Result<OpenedBlob> open_blob(ByteView blob, BlobKind kind, std::uint16_t max_version,
                             std::string_view what);

}  // namespace mocarc
