// libFuzzer target for the server's request parsing below HTTP (server/request_params.h): a
// request target's query as parameters, the from/to frame range of a clip whose frame count is
// the first byte, path segments' %XX escapes, and the refusal of unknown or repeated
// parameters. Whatever the bytes, each answers or refuses, and what it accepts is consistent.
// fuzz-libraries: mocarc_server
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_support.h"
#include "server/request_params.h"

namespace server = mocarc::server;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::int64_t frames = data[0] * 37;
  const std::string_view target(reinterpret_cast<const char*>(data + 1), size - 1);
  const server::QueryParams params = server::parse_query(target);
  for (const auto& [key, value] : params) mocarc::fuzz::require(!key.empty(), "an empty key");

  const auto refused = server::check_params(params, {"from", "to", "format", "values"});
  if (refused) mocarc::fuzz::require(refused->status == 400, "a refusal that is not a 400");

  mocarc::service::FrameRange range;
  const auto bad_range = server::parse_range(params, frames, range);
  if (bad_range) {
    mocarc::fuzz::require(bad_range->status == 400 || bad_range->status == 416,
                          "a range refusal that is not a 400 or 416");
  } else {
    mocarc::fuzz::require(
        range.first >= 0 && range.count >= 0 && range.first + range.count <= frames,
        "an accepted range outside the clip");
  }

  const std::string_view path = target.substr(0, target.find('?'));
  for (std::size_t start = 0; start <= path.size();) {
    const std::size_t slash = path.find('/', start);
    const std::string_view segment = path.substr(start, slash - start);
    const auto decoded = server::decode_segment(segment);
    if (decoded) {
      mocarc::fuzz::require(decoded->size() <= segment.size(), "a segment that grew");
      if (segment.find('%') == std::string_view::npos)
        mocarc::fuzz::require(*decoded == segment, "a segment without escapes changed");
    }
    if (slash == std::string_view::npos) break;
    start = slash + 1;
  }
  return 0;
}
