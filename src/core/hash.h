// Content hashes and checksums (xxHash from Debian's libxxhash): XXH3-64 checksums stored blobs,
// XXH3-128 identifies source files and skeletons by content.
#pragma once

#include <cstdint>
#include <string>

#include "core/bytes.h"

namespace mocarc {

std::uint64_t checksum64(ByteView data);
// 32 lowercase hex digits.
std::string content_hash_hex(ByteView data);
std::string content_hash_hex(std::string_view data);

}  // namespace mocarc
