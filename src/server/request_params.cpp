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

// A query component: %XX escapes and '+' decoded; a malformed escape kept as written.
std::string decode_component(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    if (ch == '+') {
      out += ' ';
    } else if (ch == '%' && i + 2 < text.size() && hex_digit(text[i + 1]) >= 0 &&
               hex_digit(text[i + 2]) >= 0) {
      out += static_cast<char>(hex_digit(text[i + 1]) * 16 + hex_digit(text[i + 2]));
      i += 2;
    } else {
      out += ch;
    }
  }
  return out;
}

}  // namespace

QueryParams parse_query(std::string_view target) {
  QueryParams params;
  const std::size_t question = target.find('?');
  if (question == std::string_view::npos) return params;
  std::string_view query = target.substr(question + 1);
  query = query.substr(0, query.find('#'));
  while (!query.empty()) {
    const std::size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    query = amp == std::string_view::npos ? std::string_view() : query.substr(amp + 1);
    if (pair.empty()) continue;
    const std::size_t eq = pair.find('=');
    const std::string_view key = pair.substr(0, eq);
    if (key.empty()) continue;
    const std::string_view value =
        eq == std::string_view::npos ? std::string_view() : pair.substr(eq + 1);
    params.emplace(decode_component(key), decode_component(value));
  }
  return params;
}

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
