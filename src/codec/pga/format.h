// The PGA format's limits, and how its blobs are opened (docs/format.md).
#pragma once

#include <cstdint>
#include <string>

#include "core/blob.h"
#include "core/bytes.h"
#include "core/error.h"

namespace mocarc::codec::pga {

inline constexpr int kMaxComponents = 24;
inline constexpr int kMaxPyramidLevels = 10;
inline constexpr std::uint32_t kMaxBlockFrames = 4096;
// Residual step exponents (eighth octaves above the segment's base step).
inline constexpr std::uint64_t kMaxResidualExponent = 255;

// kCorrupt, "pga: message".
Error corrupt(const std::string& message);

// Opens a header or block blob, which must be of kPgaFormatVersion (open_blob takes any version
// up to it).
Result<OpenedBlob> open_current(ByteView blob, BlobKind kind, const std::string& what);

}  // namespace mocarc::codec::pga
