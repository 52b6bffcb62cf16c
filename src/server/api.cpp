// The API's routes, one function each over the services, with the answers they share (reading
// the request: server/request_params.h); a route that grows past a screen goes to a file of its
// own.
#include "server/api.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <exception>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>

#include "core/hash.h"
#include "motion/pose_channels.h"
#include "server/clip_writer.h"
#include "server/etag.h"
#include "server/request_params.h"
#include "service/clip_codec.h"
#include "service/clip_filter.h"
#include "service/clip_json.h"
#include "service/clip_sort.h"
#include "service/decoded_frames.h"
#include "service/export.h"
#include "service/npy_export.h"
#include "service/report_json.h"
#include "service/search.h"
#include "service/storage_report.h"
#include "service/version.h"

namespace mocarc::server {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Archive errors as HTTP statuses: what the request got wrong is a 4xx; a damaged archive or a
// database that stayed busy is the server's failure.
int status_of(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidInput:
    case ErrorCode::kUsage:
      return 400;
    case ErrorCode::kNotFound:
      return 404;
    case ErrorCode::kConflict:
      return 409;
    case ErrorCode::kIo:
    case ErrorCode::kConnectionLost:  // the next request connects again
      return 503;
    case ErrorCode::kCorrupt:
    case ErrorCode::kToleranceMissed:
      break;
  }
  return 500;
}

ApiResponse from_error(const Error& error) {
  return error_response(status_of(error.code), error.message);
}

std::string dump(const nlohmann::json& doc) {
  // Names come from file paths and may hold bytes that are not UTF-8.
  return doc.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + '\n';
}

ApiResponse json_response(const nlohmann::json& doc, Endpoint endpoint) {
  ApiResponse response;
  response.body = dump(doc);
  response.endpoint = endpoint;
  return response;
}

// Weak, since a compressed and an identity response carry the same validator.
std::string etag_of(const CachedClip& clip, const service::FrameRange& range,
                    std::string_view format) {
  const store::ClipRecord& r = clip.head.record;
  const std::string key = std::to_string(r.id) + ':' + std::to_string(clip.header_checksum) + ':' +
                          r.source_hash + ':' + std::to_string(range.first) + ':' +
                          std::to_string(range.count) + ':' + std::string(format) + ':' +
                          service::version();
  return "W/" + content_etag(key);
}

std::string content_type_of(service::ExportFormat format) {
  switch (format) {
    case service::ExportFormat::kBvh:
      return "text/plain; charset=utf-8";
    case service::ExportFormat::kCsv:
      return "text/csv; charset=utf-8";
    case service::ExportFormat::kNpy:
      return "application/octet-stream";
    case service::ExportFormat::kJson:
      break;
  }
  return "application/json";
}

// About the size of a range's text, reserved so that the body is not copied as it grows:
// shortest doubles take up to 19 bytes with their separator, BVH angles about 11.
std::size_t estimated_bytes(service::ExportFormat format, const motion::Skeleton& skeleton,
                            std::int64_t frames) {
  const std::size_t channels = static_cast<std::size_t>(skeleton.channel_count());
  const std::size_t points = 2 * skeleton.joints.size();  // joints, and End Sites at most
  std::size_t per_frame = 0;
  switch (format) {
    case service::ExportFormat::kBvh:
      per_frame = 11 * channels;
      break;
    case service::ExportFormat::kCsv:
      per_frame = 19 * channels;
      break;
    case service::ExportFormat::kJson:
      per_frame = 19 * (channels + 3 * points);
      break;
    case service::ExportFormat::kNpy:
      per_frame = 4 * std::max(channels, 3 * points);
      break;
  }
  return static_cast<std::size_t>(frames) * per_frame + 64 * skeleton.joints.size() + 1024;
}

// Names for a response header: comma-separated, with bytes outside printable ASCII, ',' and '%'
// written %XX (names come from files).
std::string header_list(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& name : names) {
    if (!out.empty()) out += ',';
    for (unsigned char ch : name) {
      if (ch > 0x20 && ch < 0x7f && ch != ',' && ch != '%') {
        out += static_cast<char>(ch);
      } else {
        char escaped[4];
        std::snprintf(escaped, sizeof escaped, "%%%02X", ch);
        out += escaped;
      }
    }
  }
  return out;
}

// A range's answer before its body: its type and tag, and for npy the names of its columns.
ApiResponse range_headers(const CachedClip& clip, service::ExportFormat format, bool positions,
                          const std::string& etag) {
  ApiResponse ok;
  ok.content_type = content_type_of(format);
  ok.headers.emplace_back("ETag", etag);
  // The server compresses text for a client that asks (server/compression.h).
  ok.headers.emplace_back("Vary", "Accept-Encoding");
  if (format == service::ExportFormat::kNpy) {
    const motion::Skeleton& skeleton = clip.head.skeleton;
    ok.headers.emplace_back(
        positions ? "X-Mocarc-Points" : "X-Mocarc-Channels",
        header_list(positions ? service::point_names(skeleton) : service::channel_names(skeleton)));
  }
  return ok;
}

// HEAD of a range GET would stream: GET's headers, and a stream the server never runs for HEAD,
// so that nothing is decoded.
ApiResponse streamed_head(const CachedClip& clip, service::ExportFormat format, bool positions,
                          const std::string& etag) {
  ApiResponse head = range_headers(clip, format, positions, etag);
  head.stream = [](std::ostream&) {};
  return head;
}

// Appends what is written to a string, which then becomes the body without another copy (as
// std::ostringstream::str() would make).
class StringAppender : public std::streambuf {
 public:
  explicit StringAppender(std::string& out) : out_(out) {}

 protected:
  int_type overflow(int_type ch) override {
    if (!traits_type::eq_int_type(ch, traits_type::eof())) out_ += traits_type::to_char_type(ch);
    return traits_type::not_eof(ch);
  }
  std::streamsize xsputn(const char* text, std::streamsize n) override {
    out_.append(text, static_cast<std::size_t>(n));
    return n;
  }

 private:
  std::string& out_;
};

// GET /search?like=CLIP&from=A&to=B&top=K&collection=C: `mocarc search --like CLIP
// [--frames A:B] [--top K] [--collection C] --json`, left-out clips included.
ApiResponse search_route(ArchivePool& archives, service::SearchCorpusCache& corpus_cache,
                         const QueryParams& params) {
  if (auto bad = check_params(params, {"like", "from", "to", "top", "collection"})) return *bad;
  service::SearchRequest request;
  request.like = param(params, "like");
  if (request.like.empty()) return error_response(400, "like: the example clip is missing");
  const std::string from = param(params, "from"), to = param(params, "to");
  if (!from.empty() || !to.empty()) request.frames = from + ":" + to;
  const std::string top = param(params, "top");
  if (!top.empty()) {
    const auto value = parse_index(top, 0);
    if (!value) return error_response(400, "top '" + top + "': expected a whole number");
    request.top = *value;
  }
  const std::string collection = param(params, "collection");
  if (!collection.empty()) request.collection = collection;
  auto archive = archives.acquire();
  if (!archive) return from_error(archive.error());
  // A bad request is refused before the corpus is loaded for it.
  if (Status valid = request.validate(); !valid.ok()) return from_error(valid.error());
  const auto start = std::chrono::steady_clock::now();
  auto corpus = corpus_cache.get(**archive);
  if (!corpus) return from_error(corpus.error());
  auto result = service::search_corpus(**corpus, **archive, request);
  if (!result) return from_error(result.error());
  // As `mocarc search` says it: loading the features (when they were not held) included.
  result->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return json_response(service::search_json(*result), Endpoint::kOther);
}

}  // namespace

ApiResponse redirect(const std::string& location) {
  ApiResponse response;
  response.status = 302;
  response.content_type = "text/plain; charset=utf-8";
  response.body = "see " + location + "\n";
  response.headers.emplace_back("Location", location);
  return response;
}

ApiResponse error_response(int status, const std::string& message) {
  ApiResponse response;
  response.status = status;
  response.body = dump(nlohmann::json{{"error", message}});
  return response;
}

bool answered_inline(const ApiRequest& request, std::int64_t max_frames) {
  if (max_frames <= 0 || (request.method != "GET" && request.method != "HEAD")) return false;
  const std::string_view path = request.target.substr(0, request.target.find('?'));
  if (path == "/health" || path == "/metrics" || path.substr(0, 4) == "/ui/") return true;
  constexpr std::string_view kClips = "/clips/";
  constexpr std::string_view kFrames = "/frames";
  // "/clips/CLIP/frames", CLIP not empty.
  if (path.size() <= kClips.size() + kFrames.size() || path.substr(0, kClips.size()) != kClips ||
      path.substr(path.size() - kFrames.size()) != kFrames) {
    return false;
  }
  const auto from = parse_index(param(request.params, "from"), -1);
  const auto to = parse_index(param(request.params, "to"), -1);
  return from && to && *from >= 0 && *to >= *from && *to - *from <= max_frames;
}

ApiResponse Api::handle(const ApiRequest& request) {
  const std::string_view target = request.target;
  const std::string_view path = target.substr(0, target.find('?'));
  std::vector<std::string> segments;
  if (path.empty() || path.front() != '/') return error_response(400, "the path must start with /");
  for (std::size_t start = 1; start <= path.size();) {
    const std::size_t slash = std::min(path.find('/', start), path.size());
    auto segment = decode_segment(path.substr(start, slash - start));
    if (!segment) {
      return error_response(400,
                            "malformed percent-encoding in the path '" + std::string(path) + "'");
    }
    segments.push_back(std::move(*segment));
    start = slash + 1;
  }
  auto join = [&](std::size_t first, std::size_t end) {
    std::string name;
    for (std::size_t i = first; i < end; ++i) name += (i > first ? "/" : "") + segments[i];
    return name;
  };
  ApiResponse response;
  try {
    const std::size_t n = segments.size();
    if (request.method == "PUT" && writer_ && n >= 4 && segments[0] == "collections" &&
        segments[2] == "clips" && !segments[1].empty()) {
      response = writer_->put(segments[1], join(3, n), request);
    } else if (request.method == "DELETE" && writer_ && n >= 2 && segments[0] == "clips" &&
               segments[n - 1] != "frames" && !join(1, n).empty()) {
      response = writer_->remove(join(1, n), request.params);
    } else if (request.method != "GET" && request.method != "HEAD") {
      const bool clip_path = n >= 2 && segments[0] == "clips" && segments[n - 1] != "frames";
      response = error_response(405, std::string(request.method) + " is not served on " +
                                         std::string(path) +
                                         (writer_ && clip_path ? " (it takes GET, HEAD, DELETE)"
                                                               : " (it takes GET and HEAD)"));
      response.headers.emplace_back("Allow",
                                    writer_ && clip_path ? "GET, HEAD, DELETE" : "GET, HEAD");
    } else if (n == 1 && segments[0].empty()) {
      response = redirect("/ui/");
    } else if (n == 1 && segments[0] == "ui") {
      response = redirect("/ui/");
    } else if (n >= 2 && segments[0] == "ui") {
      response = web("/ui/" + join(1, n), request);
    } else if (n == 2 && segments[0] == "models") {
      response = model(segments[1], request.params);
    } else if (n == 1 && segments[0] == "health") {
      response = health();
    } else if (n == 1 && segments[0] == "metrics") {
      response = metrics();
    } else if (n == 1 && segments[0] == "report") {
      response = report(request.params);
    } else if (n == 1 && segments[0] == "search") {
      response = search_route(archives_, search_corpus_, request.params);
    } else if (n == 1 && segments[0] == "clips") {
      response = clips(request.params);
    } else if (n >= 3 && segments[0] == "clips" && segments[n - 1] == "frames") {
      response = frames(join(1, n - 1), request);
    } else if (n >= 2 && segments[0] == "clips" && !join(1, n).empty()) {
      response = clip(join(1, n), request.params);
    } else {
      response = error_response(404, "no such path: " + std::string(path) +
                                         " (the API has /health, /metrics, /clips, "
                                         "/clips/{clip}, /clips/{clip}/frames, /report, /search, "
                                         "/models/{id}, and the page under /ui/)");
      response.endpoint = Endpoint::kOther;
      return response;
    }
  } catch (const std::exception& e) {  // out of memory, or a library's exception
    response = error_response(500, std::string("internal error: ") + e.what());
  }
  return response;
}

ApiResponse Api::health() {
  auto archive = archives_.acquire();
  if (!archive) return from_error(archive.error());
  // The formats /clips/{clip}/frames answers, so that a client (the page) picks one without
  // trying each.
  nlohmann::json formats = nlohmann::json::array();
  for (const char* name : {"bvh", "csv", "json", "npy"}) {
    if (service::parse_export_format(name)) formats.push_back(name);
  }
  return json_response({{"status", "ok"},
                        {"version", service::version()},
                        {"schema_version", (*archive)->schema_version()},
                        {"frame_formats", std::move(formats)}},
                       Endpoint::kHealth);
}

ApiResponse Api::metrics() const {
  ApiResponse response;
  response.endpoint = Endpoint::kMetrics;
  response.content_type = "text/plain; version=0.0.4; charset=utf-8";
  response.body = metrics_.prometheus_text(heads_.stats(), tiles_.stats());
  return response;
}

ApiResponse Api::clips(const QueryParams& params) {
  auto response = [&]() -> ApiResponse {
    if (auto bad = check_params(params, {"collection", "name", "skeleton", "min_frames",
                                         "max_frames", "limit", "offset", "sort"})) {
      return *bad;
    }
    std::optional<service::ClipSort> sort;
    if (const std::string sort_text = param(params, "sort"); !sort_text.empty()) {
      auto parsed = service::parse_clip_sort(sort_text);
      if (!parsed) return from_error(parsed.error());
      sort = *parsed;
    }
    service::ClipFilterText text;
    text.collection = param(params, "collection");
    text.name = param(params, "name");
    text.skeleton = param(params, "skeleton");
    text.min_frames = param(params, "min_frames");
    text.max_frames = param(params, "max_frames");
    text.limit = param(params, "limit");
    text.offset = param(params, "offset");
    auto query = service::parse_clip_filter(text, service::FilterSpelling::kQueryParameters);
    if (!query) return from_error(query.error());
    auto archive = archives_.acquire();
    if (!archive) return from_error(archive.error());
    // Sorted otherwise than by name: every match is sorted, then the page is cut from it.
    store::ClipQuery every_match = *query;
    if (sort) {
      every_match.limit.reset();
      every_match.offset = 0;
    }
    auto page = (*archive)->query_clips(every_match);
    if (!page) return from_error(page.error());
    if (sort) {
      service::sort_clips(page->clips, *sort);
      const auto first = std::min<std::size_t>(page->clips.size(), query->offset);
      const auto end = query->limit ? std::min(page->clips.size(),
                                               first + static_cast<std::size_t>(*query->limit))
                                    : page->clips.size();
      page->clips =
          std::vector<store::ClipRecord>(page->clips.begin() + first, page->clips.begin() + end);
    }
    nlohmann::json list = nlohmann::json::array();
    for (const store::ClipRecord& c : page->clips) list.push_back(service::clip_json(c));
    return json_response({{"total", page->total},
                          {"offset", query->offset},
                          {"limit", query->limit ? nlohmann::json(*query->limit) : nullptr},
                          {"clips", std::move(list)}},
                         Endpoint::kClips);
  }();
  response.endpoint = Endpoint::kClips;
  return response;
}

ApiResponse Api::clip(const std::string& id_or_name, const QueryParams& params) {
  auto response = [&]() -> ApiResponse {
    if (auto bad = check_params(params, {})) return *bad;
    auto archive = archives_.acquire();
    if (!archive) return from_error(archive.error());
    auto record = (*archive)->resolve_clip(id_or_name);
    if (!record) return from_error(record.error());
    auto segments = (*archive)->clip_segments(record->id);
    if (!segments) return from_error(segments.error());
    return json_response(service::clip_detail_json(*record, *segments), Endpoint::kClip);
  }();
  response.endpoint = Endpoint::kClip;
  return response;
}

ApiResponse Api::report(const QueryParams& params) {
  auto response = [&]() -> ApiResponse {
    if (auto bad = check_params(params, {"top", "clip"})) return *bad;
    store::ReportOptions options;  // as `mocarc report [--top N] [--clip CLIP]`
    const std::string top = param(params, "top");
    if (!top.empty()) {
      const auto value = parse_index(top, 0);
      if (!value) return error_response(400, "top '" + top + "': expected a whole number");
      options.top = *value;
    }
    auto archive = archives_.acquire();
    if (!archive) return from_error(archive.error());
    const std::string clip = param(params, "clip");
    if (!clip.empty()) {
      auto record = (*archive)->resolve_clip(clip);
      if (!record) return from_error(record.error());
      options.clip_id = record->id;
    }
    auto report = service::storage_report(**archive, std::move(options));
    if (!report) return from_error(report.error());
    return json_response(service::storage_report_json(*report), Endpoint::kReport);
  }();
  response.endpoint = Endpoint::kReport;
  return response;
}

ApiResponse Api::model(const std::string& id_text, const QueryParams& params) {
  auto response = [&]() -> ApiResponse {
    if (auto bad = check_params(params, {})) return *bad;
    const auto id = parse_index(id_text, -1);
    if (!id || id_text.empty()) {
      return error_response(404, "no model with id '" + id_text + "' (ids are whole numbers)");
    }
    auto archive = archives_.acquire();
    if (!archive) return from_error(archive.error());
    auto model = (*archive)->model_record(*id);
    if (!model) return from_error(model.error());
    nlohmann::json clips = nlohmann::json::array();
    for (const store::ModelClip& c : model->clips) {
      clips.push_back({{"id", c.clip_id},
                       {"collection", c.collection},
                       {"name", c.name},
                       {"segments", c.segments}});
    }
    return json_response({{"id", model->id},
                          {"skeleton_id", model->skeleton_id},
                          {"kind", model->kind},
                          {"content_hash", model->content_hash},
                          {"components", model->components},
                          {"bytes", model->bytes},
                          {"segments", model->segments},
                          {"clips", std::move(clips)}},
                         Endpoint::kOther);
  }();
  response.endpoint = Endpoint::kOther;
  return response;
}

ApiResponse Api::web(const std::string& path, const ApiRequest& request) const {
  WebAnswer answer = web_.answer(path, request.if_none_match);
  ApiResponse response;
  response.status = answer.status;
  response.content_type = std::move(answer.content_type);
  response.body = std::move(answer.body);
  response.headers = std::move(answer.headers);
  response.compressible = false;
  return response;
}

Result<service::DecodedFrames> Api::decode(store::Archive& archive, const CachedClip& clip,
                                           std::int64_t first, std::int64_t count) {
  const std::int64_t id = clip.head.record.id;
  const std::vector<Tile>& tiles = clip.tiles;
  if (count == 0 || tiles.empty() || tiles_.stats().capacity_bytes == 0) {
    auto blocks = archive.load_blocks(id, first, count);
    if (!blocks) return blocks.error();
    return service::decode_frames(clip.head, *blocks, first, count);
  }
  const std::int64_t end = first + count;
  // The tile holding `first`: the last one that starts at or before it.
  auto tile = std::upper_bound(tiles.begin(), tiles.end(), first,
                               [](std::int64_t f, const Tile& t) { return f < t.first_frame; });
  --tile;
  std::vector<std::shared_ptr<const service::DecodedFrames>> held;
  std::vector<service::FramePiece> pieces;
  for (; tile != tiles.end() && tile->first_frame < end; ++tile) {
    const TileKey key{id, tile->first_frame};
    std::shared_ptr<const service::DecodedFrames> frames = tiles_.find(key);
    if (!frames) {
      auto blocks = archive.load_blocks(id, tile->first_frame, tile->frame_count);
      if (!blocks) return blocks.error();
      auto decoded =
          service::decode_frames(clip.head, *blocks, tile->first_frame, tile->frame_count);
      if (!decoded) return decoded.error();
      auto fresh = std::make_shared<const service::DecodedFrames>(std::move(*decoded));
      tiles_.insert(key, fresh, decoded_bytes(*fresh));
      frames = std::move(fresh);
    }
    pieces.push_back({tile->first_frame, frames.get()});
    held.push_back(std::move(frames));
  }
  return service::cut_range(pieces, first, count);
}

ApiResponse Api::frames(const std::string& id_or_name, const ApiRequest& request) {
  auto response = [&]() -> ApiResponse {
    if (auto bad = check_params(request.params, {"from", "to", "format", "values"})) return *bad;
    std::string format_name = param(request.params, "format");
    if (format_name.empty()) format_name = "bvh";  // as extract
    auto format = service::parse_export_format(format_name);
    if (!format) return from_error(format.error());
    // JSON carries channels and positions both; npy one or the other; BVH and CSV channels.
    const std::string values = param(request.params, "values");
    if (!values.empty() && values != "channels" && values != "positions") {
      return error_response(400, "values '" + values + "': expected channels or positions");
    }
    const bool positions = values == "positions";
    if (positions &&
        (*format == service::ExportFormat::kBvh || *format == service::ExportFormat::kCsv)) {
      return error_response(
          400, "values=positions comes as json or npy; " + format_name + " holds channels");
    }
    // Today's tags stay as they were for a request without `values`.
    const std::string variant = values.empty() ? format_name : format_name + ":" + values;

    std::shared_ptr<const CachedClip> cached;
    service::FrameRange range;
    std::string etag;
    double decode_seconds = 0.0;
    std::optional<service::DecodedFrames> decoded;
    {
      auto archive = archives_.acquire();
      if (!archive) return from_error(archive.error());
      auto id = (*archive)->resolve_clip_id(id_or_name);
      if (!id) return from_error(id.error());
      cached = heads_.find(*id);
      if (!cached) {
        auto head = (*archive)->load_clip(*id, 0, 0);
        if (!head) return from_error(head.error());
        auto spans = (*archive)->block_spans(*id);
        if (!spans) return from_error(spans.error());
        cached = make_cached_clip(std::move(*head), *spans);
        heads_.insert(cached);
      }
      if (auto bad = parse_range(request.params, cached->head.record.frames, range)) return *bad;
      if (range.count * cached->head.record.channels > max_range_values_) {
        return error_response(413, "frames " + std::to_string(range.first) + " to " +
                                       std::to_string(range.first + range.count) + " hold " +
                                       std::to_string(range.count * cached->head.record.channels) +
                                       " values, more than this server sends at once (" +
                                       std::to_string(max_range_values_) +
                                       ", --max-range-values): ask for a shorter range");
      }
      etag = etag_of(*cached, range, variant);
      if (!request.if_none_match.empty() && etag_matches(request.if_none_match, etag)) {
        ApiResponse not_modified;
        not_modified.status = 304;
        not_modified.content_type.clear();
        not_modified.headers.emplace_back("ETag", etag);
        not_modified.headers.emplace_back("Vary", "Accept-Encoding");
        return not_modified;
      }
      if (request.head && range.count * cached->head.record.channels > stream_above_values_) {
        return streamed_head(*cached, *format, positions, etag);
      }
      const auto decode_start = Clock::now();
      auto frames = decode(**archive, *cached, range.first, range.count);
      if (!frames) return from_error(frames.error());
      decode_seconds = seconds_since(decode_start);
      decoded = std::move(*frames);
    }  // the connection goes back to the pool before the text is written

    ApiResponse ok = range_headers(*cached, *format, positions, etag);
    const motion::Skeleton& skeleton = cached->head.skeleton;
    const std::int64_t value_count = range.count * cached->head.record.channels;
    auto range_frames = std::make_shared<const service::DecodedFrames>(std::move(*decoded));
    ServerMetrics& metrics = metrics_;
    const service::ExportFormat export_format = *format;
    const std::int64_t first = range.first;
    const auto frame_count = static_cast<std::int64_t>(range_frames->clip.frame_count);
    auto render = [cached, range_frames, export_format, first, positions](std::ostream& out) {
      if (export_format == service::ExportFormat::kNpy && positions) {
        service::write_npy_positions(out, cached->head.skeleton, range_frames->clip);
      } else {
        service::write_export(out, export_format, cached->head.skeleton, range_frames->clip, first,
                              range_frames->rows);
      }
    };
    if (value_count > stream_above_values_) {
      ok.stream = [render, frame_count, decode_seconds, &metrics](std::ostream& out) {
        const auto render_start = Clock::now();
        render(out);
        metrics.record_decode(decode_seconds, frame_count, seconds_since(render_start));
      };
    } else {
      const auto render_start = Clock::now();
      ok.body.reserve(estimated_bytes(export_format, skeleton, range.count));
      StringAppender appender(ok.body);
      std::ostream out(&appender);
      render(out);
      metrics.record_decode(decode_seconds, frame_count, seconds_since(render_start));
    }
    return ok;
  }();
  response.endpoint = Endpoint::kFrames;
  return response;
}

}  // namespace mocarc::server
