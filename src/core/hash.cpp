#include "core/hash.h"

#include <xxhash.h>

#include <cstdio>

namespace mocarc {

std::uint64_t checksum64(ByteView data) { return XXH3_64bits(data.data(), data.size()); }

std::string content_hash_hex(std::string_view data) {
  const XXH128_hash_t h = XXH3_128bits(data.data(), data.size());
  char text[33];
  std::snprintf(text, sizeof text, "%016llx%016llx", static_cast<unsigned long long>(h.high64),
                static_cast<unsigned long long>(h.low64));
  return text;
}

std::string content_hash_hex(ByteView data) {
  return content_hash_hex(
      std::string_view(reinterpret_cast<const char*>(data.data()), data.size()));
}

}  // namespace mocarc
