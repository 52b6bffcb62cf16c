#include "server/web_assets.h"

#include <fstream>
#include <sstream>

#include "server/etag.h"

namespace mocarc::server {

namespace {

// A folder's file larger than this is refused rather than read whole (the bundle is < 1 MB).
constexpr std::size_t kMaxFolderFileBytes = std::size_t{16} << 20;

constexpr std::string_view kAssetsPrefix = "assets/";
// The player's pages get a shell of their own when the bundle has one (player.html, which
// preloads the player's code); every other page, and a bundle without it, gets index.html.
constexpr std::string_view kPlayerPrefix = "clips/";

bool ends_with(std::string_view text, std::string_view suffix) {
  return text.size() >= suffix.size() && text.substr(text.size() - suffix.size()) == suffix;
}

// A name under the bundle's folder as a request may give it: segments of letters, digits, '.',
// '_' and '-', none empty or starting with '.', so that a request never leaves the folder.
bool safe_relative_path(std::string_view path) {
  if (path.empty() || path.size() > 200) return false;
  std::size_t start = 0;
  while (start <= path.size()) {
    const std::size_t slash = std::min(path.find('/', start), path.size());
    const std::string_view segment = path.substr(start, slash - start);
    if (segment.empty() || segment.front() == '.') return false;
    for (char ch : segment) {
      const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
                      (ch >= '0' && ch <= '9') || ch == '.' || ch == '_' || ch == '-';
      if (!ok) return false;
    }
    start = slash + 1;
  }
  return true;
}

WebAnswer plain(int status, std::string message) {
  WebAnswer answer;
  answer.status = status;
  answer.content_type = "text/plain; charset=utf-8";
  answer.body = std::move(message) + "\n";
  return answer;
}

void add_security_headers(WebAnswer& answer) {
  answer.headers.emplace_back("Content-Security-Policy", kWebContentSecurityPolicy);
  answer.headers.emplace_back("X-Content-Type-Options", "nosniff");
  answer.headers.emplace_back("Referrer-Policy", "no-referrer");
}

const char* const kNoPage =
    "<!doctype html><meta charset=utf-8><title>mocarc</title>"
    "<p>This mocarc was built without its web page (web/node_modules was missing when it was "
    "built): run scripts/setup.sh, then rebuild, or serve a built page with --web-root.</p>\n";

}  // namespace

const char* const kWebContentSecurityPolicy =
    "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self'; "
    "connect-src 'self'; object-src 'none'; base-uri 'none'; form-action 'self'; "
    "frame-ancestors 'none'";

std::string web_content_type(std::string_view name) {
  static constexpr std::pair<std::string_view, std::string_view> kTypes[] = {
      {".html", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},
      {".json", "application/json"},
      {".svg", "image/svg+xml"},
      {".png", "image/png"},
      {".ico", "image/x-icon"},
      {".woff2", "font/woff2"},
      {".txt", "text/plain; charset=utf-8"},
      {".map", "application/json"},
  };
  for (const auto& [extension, type] : kTypes) {
    if (ends_with(name, extension)) return std::string(type);
  }
  return "application/octet-stream";
}

WebAssets::WebAssets() = default;

WebAssets WebAssets::folder(std::string root) {
  WebAssets assets;
  assets.root_ = root.empty() ? std::string(".") : std::move(root);
  return assets;
}

bool WebAssets::has_page() const {
  File file;
  return find("index.html", file);
}

bool WebAssets::find(const std::string& relative, File& out) const {
  if (root_.empty()) {
    // Built once: the embedded files and their tags.
    static const std::vector<std::pair<std::string, File>> files = [] {
      std::vector<std::pair<std::string, File>> all;
      for (const EmbeddedWebFile& f : embedded_web_files()) {
        File file;
        file.body.assign(reinterpret_cast<const char*>(f.data), f.size);
        file.content_type = web_content_type(f.path);
        file.etag = content_etag(file.body);
        all.emplace_back(f.path, std::move(file));
      }
      return all;
    }();
    for (const auto& [path, file] : files) {
      if (path == relative) {
        out = file;
        return true;
      }
    }
    return false;
  }
  std::ifstream in(root_ + "/" + relative, std::ios::binary);
  if (!in) return false;
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0 || static_cast<std::size_t>(size) > kMaxFolderFileBytes) return false;
  in.seekg(0);
  out.body.resize(static_cast<std::size_t>(size));
  if (!in.read(out.body.data(), size)) return false;
  out.content_type = web_content_type(relative);
  out.etag = content_etag(out.body);
  return true;
}

WebAnswer WebAssets::answer(std::string_view path, std::string_view if_none_match) const {
  // "/ui/assets/NAME" is a file; every other /ui/ path is one of the page's shells.
  std::string_view rest = path.substr(std::min(path.size(), std::string_view("/ui/").size()));
  const bool asset = rest.substr(0, kAssetsPrefix.size()) == kAssetsPrefix;
  WebAnswer answer;
  File file;
  if (asset) {
    if (!safe_relative_path(rest) || !find(std::string(rest), file)) {
      answer = plain(404, "no such file: " + std::string(path));
      add_security_headers(answer);
      return answer;
    }
  } else if (!(rest.substr(0, kPlayerPrefix.size()) == kPlayerPrefix &&
               find("player.html", file)) &&
             !find("index.html", file)) {
    file.body = kNoPage;
    file.content_type = "text/html; charset=utf-8";
    file.etag = content_etag(file.body);
  }
  // The bundle's names change with their content, so a browser may keep them; the shell (and
  // a folder's files, which change under the same name while the page is worked on) is
  // revalidated with its ETag every time.
  const bool immutable = asset && root_.empty();
  answer.headers.emplace_back("ETag", file.etag);
  answer.headers.emplace_back("Cache-Control",
                              immutable ? "public, max-age=31536000, immutable" : "no-cache");
  add_security_headers(answer);
  if (!if_none_match.empty() && etag_matches(if_none_match, file.etag)) {
    answer.status = 304;
    return answer;
  }
  answer.content_type = std::move(file.content_type);
  answer.body = std::move(file.body);
  return answer;
}

}  // namespace mocarc::server
