// Entity tags: a content's hash as a tag, and If-None-Match's weak comparison (RFC 9110
// 13.1.2), shared by the API's ranges and the page's files.
#pragma once

#include <string>
#include <string_view>

namespace mocarc::server {

// "\"0123456789abcdef\"": the strong tag of `content` (its 64-bit checksum in hex).
std::string content_etag(std::string_view content);

// Whether If-None-Match (`*` or a comma-separated list of tags) names `etag`, compared weakly
// (a W/ prefix on either side is ignored).
bool etag_matches(std::string_view if_none_match, std::string_view etag);

}  // namespace mocarc::server
