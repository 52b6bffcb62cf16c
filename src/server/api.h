// The HTTP API's routes and answers, apart from the HTTP library (server.cpp carries requests
// and responses to and from the socket):
//   GET /health                       {"status": "ok", ...}
//   GET /metrics                      Prometheus text
//   GET /clips?collection=&name=&skeleton=&min_frames=&max_frames=&limit=&offset=
//   GET /clips/{clip}                 a clip's metadata and achieved error
//   GET /clips/{clip}/frames?from=A&to=B&format=bvh|json|csv|npy&values=channels|positions
//   PUT
//   /collections/{collection}/clips/{name}?tolerance=&target_distortion=&shell_distance=&units=&replace=
//                                     an upload (server/clip_writer.h)
//   DELETE /clips/{clip}              as `mocarc rm`
//   GET /report?top=N&clip=           the storage report, as `mocarc report --json`
//   GET /search?like=CLIP&from=A&to=B&top=K&collection=C   as `mocarc search --json --explain`
//   GET /models/{id}                  a pose model and the clips whose segments use it
//   GET /                             a redirect to /ui/
//   GET /ui/...                       the web page (server/web_assets.h)
// {clip} is an id or a name; a name's '/' may be sent raw or as %2F. Errors are JSON
// {"error": "..."}: 400 bad parameter or range, 404 unknown clip or path, 416 a range outside the
// clip. Nothing in a request reaches the file system: names and values only bind SQL parameters.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <ostream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "server/archive_pool.h"
#include "server/clip_cache.h"
#include "server/metrics.h"
#include "server/web_assets.h"
#include "service/search_corpus_cache.h"

namespace mocarc::server {

class ClipWriter;

using QueryParams = std::multimap<std::string, std::string>;  // decoded

struct ApiRequest {
  std::string_view target;  // as sent: the path, percent-encoded, then maybe '?' and a query
  const QueryParams& params;
  std::string_view if_none_match = {};  // the header's value, "" when absent
  // GET and HEAD are answered alike (the server drops HEAD's body).
  std::string_view method = "GET";
  std::string_view body = {};          // PUT's
  std::string_view content_type = {};  // the body's
  // HEAD: the server drops the body, so a range that would be streamed is not decoded.
  bool head = false;
};

struct ApiResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
  // For long ranges, instead of `body`: writes the body, which is then sent chunked.
  std::function<void(std::ostream& out)> stream;
  // False for the page's files: sent as they are, never compressed per request (brotli takes
  // seconds over the 0.5 MB script; loopback and a studio network carry it in milliseconds).
  bool compressible = true;
  Endpoint endpoint = Endpoint::kOther;
};

// Whether a request is answered in well under a millisecond from what the server holds, so
// that the I/O thread that read it answers it: GET or HEAD of /health, /metrics, the page's
// files, and ranges of at most `max_frames` frames that name both ends (a tile not decoded yet
// is decoded then, once). Decided from the request line alone.
bool answered_inline(const ApiRequest& request, std::int64_t max_frames);

class Api {
 public:
  // Ranges of more than `stream_above_values` values (frames x channels) are streamed; those
  // of more than `max_range_values` are refused (413).
  Api(ArchivePool& archives, ClipCache& heads, TileCache& tiles, ServerMetrics& metrics,
      std::int64_t stream_above_values,
      std::int64_t max_range_values = std::numeric_limits<std::int64_t>::max())
      : archives_(archives),
        heads_(heads),
        tiles_(tiles),
        metrics_(metrics),
        stream_above_values_(stream_above_values),
        max_range_values_(max_range_values) {}

  // Never throws for bad input; a request that fails inside (a corrupt archive, SQLite busy
  // past its timeout) is a 5xx with the reason.
  ApiResponse handle(const ApiRequest& request);

  // Serves the page from a folder (--web-root) instead of the embedded files.
  void serve_web_from(std::string root) { web_ = WebAssets::folder(std::move(root)); }
  // Where PUT and DELETE go; without one, the API is read-only (405).
  void set_writer(ClipWriter* writer) { writer_ = writer; }

 private:
  ApiResponse health();
  ApiResponse metrics() const;
  ApiResponse clips(const QueryParams& params);
  ApiResponse clip(const std::string& id_or_name, const QueryParams& params);
  ApiResponse frames(const std::string& id_or_name, const ApiRequest& request);
  ApiResponse report(const QueryParams& params);
  ApiResponse model(const std::string& id, const QueryParams& params);
  ApiResponse web(const std::string& path, const ApiRequest& request) const;
  // The range from the clip's cached tiles, decoding (and caching) those that are not, with its
  // channel rows (service/decoded_frames.h).
  Result<service::DecodedFrames> decode(store::Archive& archive, const CachedClip& clip,
                                        std::int64_t first, std::int64_t count);

  ArchivePool& archives_;
  service::SearchCorpusCache search_corpus_;  // between /search requests
  ClipCache& heads_;
  TileCache& tiles_;
  ServerMetrics& metrics_;
  const std::int64_t stream_above_values_;
  WebAssets web_;
  const std::int64_t max_range_values_;
  ClipWriter* writer_ = nullptr;
};

// A 302 to `location`.
ApiResponse redirect(const std::string& location);

// A JSON error answer: {"error": message}.
ApiResponse error_response(int status, const std::string& message);

}  // namespace mocarc::server
