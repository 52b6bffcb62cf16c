#include "server/request_params.h"

#include <charconv>

namespace mocarc::server {

namespace {

int hex_digit(char ch) {
  if (ch >= '0' && ch <= '9') return ch - '0';
  if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
  if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
  return -1;
}

}  // namespace

std::optional<std::string> decode_segment(std::string_view segment) {
  std::string out;
  out.reserve(segment.size());
  for (std::size_t i = 0; i < segment.size(); ++i) {
    if (segment[i] != '%') {
      out += segment[i];
      continue;
    }
    if (i + 2 >= segment.size()) return std::nullopt;
    const int high = hex_digit(segment[i + 1]);
    const int low = hex_digit(segment[i + 2]);
    if (high < 0 || low < 0) return std::nullopt;
    out += static_cast<char>(high * 16 + low);
    i += 2;
  }
  return out;
}

std::string param(const QueryParams& params, const std::string& key) {
  const auto found = params.find(key);
  return found == params.end() ? std::string() : found->second;
}

std::optional<ApiResponse> check_params(const QueryParams& params,
                                        std::initializer_list<std::string_view> allowed) {
  for (auto it = params.begin(); it != params.end(); it = params.upper_bound(it->first)) {
    bool known = false;
    for (std::string_view name : allowed) known = known || it->first == name;
    if (!known) {
      std::string names;
      for (std::string_view name : allowed) {
        names += (names.empty() ? "" : ", ") + std::string(name);
      }
      return error_response(400, "unknown parameter '" + it->first + "'" +
                                     (names.empty() ? std::string(" (this path takes none)")
                                                    : " (this path takes " + names + ")"));
    }
    if (params.count(it->first) > 1) {
      return error_response(400, "parameter '" + it->first + "' is given more than once");
    }
  }
  return std::nullopt;
}

std::optional<std::int64_t> parse_index(const std::string& text, std::int64_t fallback) {
  if (text.empty()) return fallback;
  if (text.find_first_not_of("0123456789") != std::string::npos) return std::nullopt;
  std::int64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

std::optional<ApiResponse> parse_range(const QueryParams& params, std::int64_t frames,
                                       service::FrameRange& range) {
  const std::string from_text = param(params, "from");
  const std::string to_text = param(params, "to");
  const auto from = parse_index(from_text, 0);
  const auto to = parse_index(to_text, frames);
  if (!from || !to) {
    return error_response(400, std::string(!from ? "from '" + from_text : "to '" + to_text) +
                                   "': expected a frame index (a non-negative whole number)");
  }
  if (*from > frames || *to > frames) {
    return error_response(416, "frames " + std::to_string(*from) + " to " + std::to_string(*to) +
                                   " are outside the clip, which has " + std::to_string(frames) +
                                   " frames");
  }
  if (*from > *to) {
    return error_response(400, "the range from=" + std::to_string(*from) +
                                   " to=" + std::to_string(*to) + " is reversed");
  }
  range = service::FrameRange{*from, *to - *from};
  return std::nullopt;
}

}  // namespace mocarc::server
