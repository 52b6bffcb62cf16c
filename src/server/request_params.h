// Reading a request for the routes: its query as parameters, a path segment's %XX escapes, a
// parameter's value, unknown or repeated parameters refused by name, and the from/to frame
// range. Each refusal is the route's answer (a 400 or 416), ready to send.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>

#include "server/api.h"
#include "service/clip_codec.h"

namespace mocarc::server {

// The query of a request target ("/clips?name=cmu%2F*&limit=2") as decoded parameters: split
// at '&', each at its first '=', with %XX escapes and '+' (a space, as forms send it) decoded.
// A malformed escape is kept as written, so that the route reports the value it was given.
QueryParams parse_query(std::string_view target);

// One path segment with its %XX escapes decoded (so %2F is a '/' inside the segment); nothing
// when an escape is malformed.
std::optional<std::string> decode_segment(std::string_view segment);

// The parameter's value, "" when it is absent.
std::string param(const QueryParams& params, const std::string& key);

// A parameter the route does not take, or one given twice, is refused by name: a misspelt
// filter must not quietly list everything.
std::optional<ApiResponse> check_params(const QueryParams& params,
                                        std::initializer_list<std::string_view> allowed);

// A frame index as `from` or `to` writes it; `fallback` when the parameter is empty.
std::optional<std::int64_t> parse_index(const std::string& text, std::int64_t fallback);

// from/to as `extract --frames from:to` reads them: 0-based, from inclusive, to exclusive,
// either may be left out. A malformed or reversed range is a 400; one past the clip's end a 416.
std::optional<ApiResponse> parse_range(const QueryParams& params, std::int64_t frames,
                                       service::FrameRange& range);

}  // namespace mocarc::server
