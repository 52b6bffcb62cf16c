// libFuzzer target for the upload's multipart/form-data parser (server/multipart.h): whatever
// the bytes, it returns parts or an error, and each part's data lies inside the body.
// fuzz-libraries: mocarc_server
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "server/multipart.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  // The first line is the Content-Type header, the rest the body.
  const std::size_t newline = input.find('\n');
  const std::string_view content_type = input.substr(0, newline);
  const std::string_view body =
      newline == std::string_view::npos ? std::string_view() : input.substr(newline + 1);
  const auto boundary = mocarc::server::multipart_boundary(content_type);
  auto parts = mocarc::server::parse_multipart(body, boundary.value_or("b0undary"));
  if (parts) {
    for (const mocarc::server::FormPart& part : *parts) {
      if (part.data.data() < body.data() ||
          part.data.data() + part.data.size() > body.data() + body.size()) {
        std::abort();
      }
    }
  }
  return 0;
}
