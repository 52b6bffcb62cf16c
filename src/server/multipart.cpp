#include "server/multipart.h"

namespace mocarc::server {

namespace {

char lower(char ch) { return ch >= 'A' && ch <= 'Z' ? static_cast<char>(ch - 'A' + 'a') : ch; }

bool iequal(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (lower(a[i]) != lower(b[i])) return false;
  }
  return true;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// The value of `key` among a header's `; key=value` parameters, quoted or not.
std::optional<std::string> parameter(std::string_view header, std::string_view key) {
  std::size_t i = header.find(';');
  while (i != std::string_view::npos && i < header.size()) {
    ++i;
    while (i < header.size() && (header[i] == ' ' || header[i] == '\t')) ++i;
    const std::size_t eq = header.find('=', i);
    if (eq == std::string_view::npos) return std::nullopt;
    const std::string_view name = trim(header.substr(i, eq - i));
    std::size_t j = eq + 1;
    std::string value;
    if (j < header.size() && header[j] == '"') {
      ++j;
      while (j < header.size() && header[j] != '"') {
        if (header[j] == '\\' && j + 1 < header.size()) ++j;
        value += header[j++];
      }
      if (j >= header.size()) return std::nullopt;  // an unclosed quote
      ++j;
    } else {
      while (j < header.size() && header[j] != ';') value += header[j++];
      value = std::string(trim(value));
    }
    if (iequal(name, key)) return value;
    i = header.find(';', j);
  }
  return std::nullopt;
}

Error malformed(std::size_t at, const std::string& what) {
  return make_error(ErrorCode::kInvalidInput,
                    "multipart body, byte " + std::to_string(at) + ": " + what);
}

}  // namespace

std::optional<std::string> multipart_boundary(std::string_view content_type) {
  const std::string_view type = trim(content_type.substr(0, content_type.find(';')));
  if (!iequal(type, "multipart/form-data")) return std::nullopt;
  auto boundary = parameter(content_type, "boundary");
  // RFC 2046: 1 to 70 characters.
  if (!boundary || boundary->empty() || boundary->size() > 70) return std::nullopt;
  return boundary;
}

Result<std::vector<FormPart>> parse_multipart(std::string_view body, std::string_view boundary) {
  if (boundary.empty()) return malformed(0, "no boundary");
  const std::string delimiter = "--" + std::string(boundary);
  // The first delimiter may follow a preamble; later ones follow a CRLF.
  std::size_t at = body.find(delimiter);
  if (at == std::string_view::npos) return malformed(0, "no '" + delimiter + "' line");
  std::vector<FormPart> parts;
  const std::string next_delimiter = "\r\n" + delimiter;
  for (;;) {
    at += delimiter.size();
    if (body.substr(at, 2) == "--") return parts;  // the closing delimiter
    // The rest of the delimiter line: optional spaces, then CRLF.
    while (at < body.size() && (body[at] == ' ' || body[at] == '\t')) ++at;
    if (body.substr(at, 2) != "\r\n")
      return malformed(at, "expected a line end after the boundary");
    at += 2;
    FormPart part;
    bool disposition = false;
    for (;;) {  // the part's headers, up to an empty line
      const std::size_t end = body.find("\r\n", at);
      if (end == std::string_view::npos) return malformed(at, "a part's headers do not end");
      const std::string_view line = body.substr(at, end - at);
      at = end + 2;
      if (line.empty()) break;
      const std::size_t colon = line.find(':');
      if (colon == std::string_view::npos) return malformed(at, "a header line without ':'");
      const std::string_view name = trim(line.substr(0, colon));
      const std::string_view value = trim(line.substr(colon + 1));
      if (iequal(name, "Content-Disposition")) {
        if (!iequal(trim(value.substr(0, value.find(';'))), "form-data")) {
          return malformed(at, "a part that is not form-data");
        }
        auto field = parameter(value, "name");
        if (!field) return malformed(at, "a part without a name");
        part.name = std::move(*field);
        part.filename = parameter(value, "filename").value_or("");
        disposition = true;
      }
    }
    if (!disposition) return malformed(at, "a part without Content-Disposition");
    const std::size_t end = body.find(next_delimiter, at);
    if (end == std::string_view::npos) return malformed(at, "a part that does not end");
    part.data = body.substr(at, end - at);
    parts.push_back(std::move(part));
    at = end + 2;
  }
}

}  // namespace mocarc::server
