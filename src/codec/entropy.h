// The entropy coder: zstd, with the decompressed size capped so that a hostile frame cannot
// demand a huge allocation.
#pragma once

#include "core/bytes.h"
#include "core/error.h"

namespace mocarc::codec {

Bytes zstd_compress(ByteView data, int level = 19);
Result<Bytes> zstd_decompress(ByteView data, std::size_t max_bytes, std::string_view what);

}  // namespace mocarc::codec
