#include "server/etag.h"

#include <cstdint>
#include <cstdio>

#include "core/bytes.h"
#include "core/hash.h"

namespace mocarc::server {

std::string content_etag(std::string_view content) {
  char text[24];
  std::snprintf(text, sizeof text, "%016llx",
                static_cast<unsigned long long>(checksum64(ByteView(
                    reinterpret_cast<const std::uint8_t*>(content.data()), content.size()))));
  return "\"" + std::string(text) + "\"";
}

bool etag_matches(std::string_view header, std::string_view etag) {
  auto strip_weak = [](std::string_view tag) {
    return tag.substr(0, 2) == "W/" ? tag.substr(2) : tag;
  };
  const std::string_view wanted = strip_weak(etag);
  while (!header.empty()) {
    const std::size_t comma = header.find(',');
    std::string_view tag = header.substr(0, comma);
    header = comma == std::string_view::npos ? std::string_view() : header.substr(comma + 1);
    while (!tag.empty() && (tag.front() == ' ' || tag.front() == '\t')) tag.remove_prefix(1);
    while (!tag.empty() && (tag.back() == ' ' || tag.back() == '\t')) tag.remove_suffix(1);
    if (tag == "*" || strip_weak(tag) == wanted) return true;
  }
  return false;
}

}  // namespace mocarc::server
