// multipart/form-data bodies (RFC 7578), as a browser's form or `curl -F` sends them: the parts
// between `--BOUNDARY` lines, each with its headers. Only what an upload needs is kept: the
// field name, the file name and the content. Hostile input is an error, never a crash
// (fuzz/multipart_fuzz.cpp).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.h"

namespace mocarc::server {

struct FormPart {
  std::string name;       // Content-Disposition's name=
  std::string filename;   // its filename=, "" when absent
  std::string_view data;  // into the body given to parse_multipart
};

// The boundary of a Content-Type "multipart/form-data; boundary=..."; nothing for another type.
std::optional<std::string> multipart_boundary(std::string_view content_type);

// The parts of `body`; a kInvalidInput error saying what is wrong and at which byte.
Result<std::vector<FormPart>> parse_multipart(std::string_view body, std::string_view boundary);

}  // namespace mocarc::server
