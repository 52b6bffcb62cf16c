// The web page `mocarc serve` answers under /ui/ (web/, bundled by web/build.mjs): the files
// embedded in the binary at build time (cmake/embed_web.cmake), or those of a folder given with
// --web-root, read on each request so that a rebuilt page shows on reload.
//   /ui/assets/NAME  a bundled file; its name holds its content hash, so it may be kept for good
//   /ui/...          any other path is the page's one shell (index.html), which routes itself
// Every answer carries a strong ETag (the content's hash), a Content-Security-Policy that lets
// the page load and fetch only from its own origin, and nosniff.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace mocarc::server {

// One file as the generated source (cmake/embed_web.cmake) holds it.
struct EmbeddedWebFile {
  const char* path;  // relative to the bundle's folder: "index.html", "assets/app-HASH.js"
  const unsigned char* data;
  std::size_t size;
};
// Defined by the generated source; empty when the page was not built.
const std::vector<EmbeddedWebFile>& embedded_web_files();

struct WebAnswer {
  int status = 200;
  std::string content_type;
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
};

class WebAssets {
 public:
  // The embedded files.
  WebAssets();
  // The files of `root` instead (--web-root), read per request.
  static WebAssets folder(std::string root);

  // `path` is the request's path with its escapes decoded, from "/ui" on.
  WebAnswer answer(std::string_view path, std::string_view if_none_match) const;

  // Whether there is a page to serve (false for a build without node, see docs/web.md).
  bool has_page() const;

 private:
  struct File {
    std::string content_type;
    std::string body;
    std::string etag;
  };
  // The file at `relative` ("index.html", "assets/..."), or false.
  bool find(const std::string& relative, File& out) const;

  std::string root_;  // "" for the embedded files
};

// The Content-Type for a file name's extension.
std::string web_content_type(std::string_view file_name);

// The Content-Security-Policy of the page: its own origin only, no inline script or style.
extern const char* const kWebContentSecurityPolicy;

}  // namespace mocarc::server
