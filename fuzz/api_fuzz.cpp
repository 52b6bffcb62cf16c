// libFuzzer target for the server's routing and answers below HTTP (server::Api::handle) over
// a read-only archive of two clips ingested from tests/data: every path, query, method,
// If-None-Match and body. Whatever the bytes, the answer is a status below 500 (the archive is
// healthy, so a 5xx is the server's fault), a JSON answer parses, and a streamed range writes.
// Input: one byte (its low two bits the method: GET, HEAD, PUT, DELETE), then the request
// target, '\n', the If-None-Match value, '\n', the body.
// fuzz-libraries: mocarc_cli
#include <stdlib.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <string_view>

#include "app.h"
#include "fuzz_support.h"
#include "server/api.h"
#include "server/archive_pool.h"
#include "server/clip_cache.h"
#include "server/metrics.h"
#include "server/request_params.h"

namespace server = mocarc::server;
namespace fs = std::filesystem;

namespace {

// The archive, its caches and the Api, made on the first input and kept: the inputs only read.
struct Served {
  fs::path dir;
  std::unique_ptr<server::ArchivePool> pool;
  server::ClipCache heads{std::size_t{1} << 20};
  server::TileCache tiles{std::size_t{1} << 20};
  server::ServerMetrics metrics;
  std::unique_ptr<server::Api> api;

  Served() {
    std::string pattern = (fs::temp_directory_path() / "mocarc-api-fuzz-XXXXXX").string();
    mocarc::fuzz::require(mkdtemp(pattern.data()) != nullptr, "a temporary directory");
    dir = pattern;
    const std::string db = (dir / "a.db").string();
    const std::string walk = std::string(MOCARC_FUZZ_DATA_DIR) + "/dataset-1_walk_normal_002.bvh";
    const std::string cmu = std::string(MOCARC_FUZZ_DATA_DIR) + "/02_01.bvh";
    const char* argv[] = {"mocarc", "ingest", "--db", db.c_str(), walk.c_str(), cmu.c_str()};
    std::ostringstream out, err;
    mocarc::fuzz::require(mocarc::cli::run(6, argv, out, err) == 0, "the archive's ingest");
    auto opened = server::ArchivePool::open(db);
    mocarc::fuzz::require(opened.ok(), "the archive opens");
    pool = std::move(*opened);
    // Small limits, so that a long range is streamed (and written here) and a longer one is
    // refused rather than decoded at length.
    api = std::make_unique<server::Api>(*pool, heads, tiles, metrics, std::int64_t{1} << 12,
                                        std::int64_t{1} << 16);
  }
  ~Served() {
    api.reset();
    pool.reset();
    std::error_code ignored;
    fs::remove_all(dir, ignored);
  }
};

std::string_view take_line(std::string_view& rest) {
  const std::size_t end = rest.find('\n');
  const std::string_view line = rest.substr(0, end);
  rest = end == std::string_view::npos ? std::string_view{} : rest.substr(end + 1);
  return line;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Served served;
  if (size == 0) return 0;
  static constexpr std::string_view kMethods[] = {"GET", "HEAD", "PUT", "DELETE"};
  const std::string_view method = kMethods[data[0] & 3];
  std::string_view rest(reinterpret_cast<const char*>(data + 1), size - 1);
  const std::string_view target = take_line(rest);
  const std::string_view if_none_match = take_line(rest);
  const server::QueryParams params = server::parse_query(target);
  const server::ApiRequest request{.target = target,
                                   .params = params,
                                   .if_none_match = if_none_match,
                                   .method = method,
                                   .body = rest,
                                   .content_type = "application/octet-stream",
                                   .head = method == "HEAD"};
  const server::ApiResponse response = served.api->handle(request);
  mocarc::fuzz::require(response.status >= 200 && response.status < 500,
                        "a status outside 2xx to 4xx from a healthy archive");
  if (request.head) return 0;  // the server sends no body, and a streamed range is not decoded
  if (response.stream) {
    std::ostringstream body;
    response.stream(body);
    mocarc::fuzz::require(!body.str().empty(), "a streamed answer without a body");
  } else if (response.content_type.rfind("application/json", 0) == 0) {
    mocarc::fuzz::require(nlohmann::json::accept(response.body),
                          "a JSON answer that does not parse");
  }
  return 0;
}
