// The HTTP API end to end: a server on an ephemeral loopback port over an archive ingested from
// tests/data, queried with the tests' HTTP client (support/http_client.h). Ranges are compared byte
// for byte with what `mocarc extract` writes for the same range.
#include "server/server.h"

#include <gtest/gtest.h>

#include <atomic>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "app.h"
#include "server/running_server.h"
#include "service/ingest.h"
#include "support/http_client.h"
#include "support/test_support.h"

namespace mocarc::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using servertest::CliRun;
using servertest::mocarc;
using servertest::RunningServer;

class ServerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir;
    const fs::path src = *dir_ / "src";
    fs::create_directories(src / "cmu");
    fs::copy_file(test::data_file("02_01.bvh"), src / "cmu" / "02_01.bvh");
    fs::copy_file(test::data_file("05_01.bvh"), src / "cmu" / "05_01.bvh");
    fs::copy_file(test::data_file("dataset-1_dash_normal_001.bvh"), src / "dash.bvh");
    fs::copy_file(test::data_file("fixtures/mixamo_colon_names.bvh"), src / "mixamo.bvh");
    db_ = new std::string((*dir_ / "a.db").string());
    const CliRun in = mocarc({"ingest", "--db", *db_, src.string()});
    ASSERT_EQ(in.status, 0) << in.err;
  }
  static void TearDownTestSuite() {
    delete db_;
    delete dir_;
  }

  ServerOptions options() const {
    ServerOptions o;
    o.db_path = *db_;
    o.port = 0;
    o.threads = 2;
    return o;
  }

  static json clips_json() { return json::parse(mocarc({"ls", "--db", *db_, "--json"}).out); }
  static std::int64_t id_of(const std::string& name) {
    for (const auto& c : clips_json()) {
      if (c["name"] == name) return c["id"].get<std::int64_t>();
    }
    ADD_FAILURE() << "no clip " << name;
    return 0;
  }

  static test::TempDir* dir_;
  static std::string* db_;
};

test::TempDir* ServerTest::dir_ = nullptr;
std::string* ServerTest::db_ = nullptr;

// Checks that an error answer has the status and a JSON {"error": "..."} body.
void expect_error(const std::optional<test::HttpResponse>& res, int status,
                  const std::string& path) {
  ASSERT_TRUE(res) << path;
  EXPECT_EQ(res->status, status) << path << ": " << res->body;
  EXPECT_EQ(res->header("Content-Type"), "application/json") << path;
  const json body = json::parse(res->body, nullptr, false);
  ASSERT_TRUE(body.is_object()) << path << ": " << res->body;
  ASSERT_TRUE(body.contains("error")) << path << ": " << res->body;
  EXPECT_FALSE(body["error"].get<std::string>().empty()) << path;
}

TEST_F(ServerTest, HealthAndEphemeralPort) {
  RunningServer server(options());
  EXPECT_GT(server->port(), 0);
  EXPECT_EQ(server->url(), "http://127.0.0.1:" + std::to_string(server->port()));
  auto res = server.client().get("/health");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  const json body = json::parse(res->body);
  EXPECT_EQ(body["status"], "ok");
  EXPECT_GT(body["schema_version"].get<int>(), 0);
}

TEST_F(ServerTest, ListsClipsLikeLs) {
  RunningServer server(options());
  auto client = server.client();
  auto res = client.get("/clips");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  const json all = json::parse(res->body);
  EXPECT_EQ(all["clips"], clips_json());
  EXPECT_EQ(all["total"], 4);
  EXPECT_TRUE(all["limit"].is_null());

  struct Case {
    std::string query;
    std::vector<std::string> ls_flags;
  };
  const Case cases[] = {
      {"name=cmu/*", {"--name", "cmu/*"}},
      {"name=*0%5B15%5D_01", {"--name", "*0[15]_01"}},
      {"min_frames=300", {"--min-frames", "300"}},
      {"max_frames=400&min_frames=21", {"--max-frames", "400", "--min-frames", "21"}},
      {"limit=2&offset=1", {"--limit", "2", "--offset", "1"}},
      {"collection=default&limit=0", {"--collection", "default", "--limit", "0"}},
  };
  for (const Case& c : cases) {
    auto page = client.get("/clips?" + c.query);
    ASSERT_TRUE(page);
    ASSERT_EQ(page->status, 200) << c.query << ": " << page->body;
    std::vector<std::string> args = {"ls", "--db", *db_, "--json"};
    args.insert(args.end(), c.ls_flags.begin(), c.ls_flags.end());
    const CliRun ls = mocarc(args);
    ASSERT_EQ(ls.status, 0) << ls.err;
    EXPECT_EQ(json::parse(page->body)["clips"], json::parse(ls.out)) << c.query;
  }
  const json cmu = json::parse(client.get("/clips?name=cmu/*")->body);
  EXPECT_EQ(cmu["total"], 2);
  const json paged = json::parse(client.get("/clips?limit=2&offset=1")->body);
  EXPECT_EQ(paged["total"], 4);
  EXPECT_EQ(paged["clips"].size(), 2u);
  EXPECT_EQ(paged["clips"][0], all["clips"][1]);

  const std::int64_t skeleton = json::parse(client.get("/clips/dash")->body)["skeleton_id"];
  const json by_skeleton =
      json::parse(client.get("/clips?skeleton=" + std::to_string(skeleton))->body);
  ASSERT_GE(by_skeleton["clips"].size(), 1u);
  for (const auto& c : by_skeleton["clips"]) {
    EXPECT_EQ(json::parse(
                  client.get("/clips/" + std::to_string(c["id"].get<int>()))->body)["skeleton_id"],
              skeleton);
  }
}

TEST_F(ServerTest, ClipDetailByIdAndByNameWithSlashes) {
  RunningServer server(options());
  auto client = server.client();
  const std::int64_t id = id_of("cmu/02_01");
  for (const std::string& path : {"/clips/" + std::to_string(id), std::string("/clips/cmu/02_01"),
                                  std::string("/clips/cmu%2F02_01")}) {
    auto res = client.get(path);
    ASSERT_TRUE(res) << path;
    ASSERT_EQ(res->status, 200) << path << ": " << res->body;
    const json clip = json::parse(res->body);
    EXPECT_EQ(clip["id"], id) << path;
    EXPECT_EQ(clip["name"], "cmu/02_01");
    EXPECT_EQ(clip["frames"], 344);
    for (const char* key : {"max_err", "mean_err", "d", "error_target", "error_target_kind",
                            "stored_bytes", "raw_f32_bytes", "ratio", "source_hash", "codec"}) {
      EXPECT_TRUE(clip.contains(key)) << key;
    }
    EXPECT_GT(clip["max_err"].get<double>(), 0.0);
    // The tolerance holds on the clip's metric (the default: ACL's shell, the units detected).
    EXPECT_LE(clip["metric_max_err"].get<double>(), clip["error_target"].get<double>());
    // Its segments cover the clip, each with the model it uses.
    ASSERT_TRUE(clip["segments"].is_array()) << res->body;
    ASSERT_FALSE(clip["segments"].empty());
    std::int64_t next = 0;
    for (const json& segment : clip["segments"]) {
      EXPECT_EQ(segment["first_frame"], next);
      next += segment["frame_count"].get<std::int64_t>();
      ASSERT_TRUE(segment["model"].is_object()) << segment.dump();
      EXPECT_EQ(segment["model"]["content_hash"].get<std::string>().size(), 32u);
      EXPECT_GE(segment["model"]["clips"].get<std::int64_t>(), 1);
    }
    EXPECT_EQ(next, 344);
  }
}

class RangeTest : public ServerTest, public ::testing::WithParamInterface<std::size_t> {};

// With decoded tiles cached (each range asked twice: decoded, then cut from the cache) and
// without.
TEST_P(RangeTest, RangesAreByteIdenticalToExtract) {
  ServerOptions o = options();
  o.stream_above_values = 96 * 200;  // so that the longest range here goes out chunked
  o.tile_cache_bytes = GetParam();
  RunningServer server(o);
  auto client = server.client();
  struct Case {
    std::string clip;
    std::int64_t from, to;
  };
  // Ranges inside one block, across block boundaries, the whole clip, one frame, none.
  const Case cases[] = {{"cmu/02_01", 120, 240}, {"cmu/02_01", 200, 300}, {"cmu/05_01", 0, 599},
                        {"cmu/05_01", 255, 513}, {"dash", 3, 4},          {"mixamo", 0, 1},
                        {"cmu/02_01", 7, 7}};
  for (const Case& c : cases) {
    for (const std::string format : {"bvh", "json", "csv", "json", "npy"}) {
      const std::string label =
          c.clip + " " + std::to_string(c.from) + ":" + std::to_string(c.to) + " " + format;
      const CliRun extract =
          mocarc({"extract", "--db", *db_, c.clip, "--frames",
                  std::to_string(c.from) + ":" + std::to_string(c.to), "--format", format});
      ASSERT_EQ(extract.status, 0) << label << ": " << extract.err;
      const std::string path = "/clips/" + c.clip + "/frames?from=" + std::to_string(c.from) +
                               "&to=" + std::to_string(c.to) + "&format=" + format;
      auto res = client.get(path);
      ASSERT_TRUE(res) << label;
      ASSERT_EQ(res->status, 200) << label << ": " << res->body;
      EXPECT_TRUE(res->body == extract.out) << label << ": the served bytes differ from extract's";
      EXPECT_EQ(res->header("Content-Type"), format == "json"  ? "application/json"
                                             : format == "csv" ? "text/csv; charset=utf-8"
                                             : format == "npy" ? "application/octet-stream"
                                                               : "text/plain; charset=utf-8");
      const CliRun ls = mocarc({"ls", "--db", *db_, "--json", "--name", c.clip});
      const std::int64_t channels = json::parse(ls.out)[0]["channels"];
      const bool long_range = (c.to - c.from) * channels > o.stream_above_values;
      if (long_range) {
        EXPECT_EQ(res->header("Transfer-Encoding"), "chunked") << label;
        EXPECT_FALSE(res->has_header("Content-Length")) << label;
      } else {
        EXPECT_EQ(res->header("Content-Length"), std::to_string(extract.out.size())) << label;
      }
      EXPECT_FALSE(res->header("ETag").empty()) << label;
      EXPECT_EQ(res->header("Vary"), "Accept-Encoding") << label;
    }
  }
  // No parameters: the whole clip as BVH, as extract without --frames and --format.
  auto whole = client.get("/clips/dash/frames");
  ASSERT_TRUE(whole);
  EXPECT_EQ(whole->body, mocarc({"extract", "--db", *db_, "dash"}).out);
  // Compressed when the client asks, and the same bytes once decompressed.
  auto gzip = client.get("/clips/cmu/02_01/frames?from=0&to=100&format=json",
                         {{"Accept-Encoding", "gzip"}});
  ASSERT_TRUE(gzip);
  EXPECT_EQ(gzip->status, 200);
  EXPECT_EQ(gzip->header("Content-Encoding"), "gzip");
  EXPECT_EQ(
      gzip->body,
      mocarc({"extract", "--db", *db_, "cmu/02_01", "--frames", "0:100", "--format", "json"}).out);
  const std::string metrics_text = client.get("/metrics")->body;
  const bool caching = GetParam() > 0;
  EXPECT_EQ(metrics_text.find("mocarc_tile_cache_hits_total 0\n") == std::string::npos, caching);
}

INSTANTIATE_TEST_SUITE_P(TileCache, RangeTest,
                         ::testing::Values(std::size_t{0}, std::size_t{64} << 20));

TEST_F(ServerTest, EtagAnswersIfNoneMatchWith304) {
  RunningServer server(options());
  auto client = server.client();
  const std::string path = "/clips/cmu/02_01/frames?from=10&to=20&format=json";
  auto first = client.get(path);
  ASSERT_TRUE(first);
  const std::string etag = first->header("ETag");
  ASSERT_FALSE(etag.empty());

  auto again = client.get(path);
  EXPECT_EQ(again->header("ETag"), etag);
  auto cached = client.get(path, {{"If-None-Match", etag}});
  ASSERT_TRUE(cached);
  EXPECT_EQ(cached->status, 304);
  EXPECT_TRUE(cached->body.empty());
  EXPECT_EQ(cached->header("ETag"), etag);
  auto listed = client.get(path, {{"If-None-Match", "\"x\", " + etag}});
  EXPECT_EQ(listed->status, 304);
  auto star = client.get(path, {{"If-None-Match", "*"}});
  EXPECT_EQ(star->status, 304);
  auto other = client.get(path, {{"If-None-Match", "W/\"0000000000000000\""}});
  EXPECT_EQ(other->status, 200);
  EXPECT_EQ(other->body, first->body);

  // Another range, another format, another clip: other tags.
  std::set<std::string> tags = {etag};
  for (const char* p : {"/clips/cmu/02_01/frames?from=10&to=21&format=json",
                        "/clips/cmu/02_01/frames?from=10&to=20&format=bvh",
                        "/clips/cmu/05_01/frames?from=10&to=20&format=json"}) {
    auto res = client.get(p);
    ASSERT_TRUE(res);
    EXPECT_TRUE(tags.insert(res->header("ETag")).second) << p;
  }
  // The tag names the stored bytes, not the server: a new server gives the same.
  RunningServer second(options());
  EXPECT_EQ(second.client().get(path)->header("ETag"), etag);
}

// HEAD answers with the headers GET sends, streamed (chunked) or not, and no body: the next
// request on the connection is read as a request.
TEST_F(ServerTest, HeadOfARangeSendsTheHeadersGetSends) {
  ServerOptions o = options();
  o.stream_above_values = 96 * 50;  // cmu/02_01 has 96 channels: 0:60 streams, 0:40 does not
  RunningServer server(o);
  auto client = server.client();
  for (const std::string range : {"from=0&to=40", "from=0&to=60"}) {
    for (const std::string format : {"bvh", "json", "csv", "npy"}) {
      for (const std::string coding : {"", "br"}) {
        const std::string path = "/clips/cmu/02_01/frames?" + range + "&format=" + format;
        const std::string label = path + " " + coding;
        const test::HttpHeaders asked =
            coding.empty() ? test::HttpHeaders{} : test::HttpHeaders{{"Accept-Encoding", coding}};
        auto get = client.request("GET", path, asked);
        auto head = client.request("HEAD", path, asked);
        ASSERT_TRUE(get && head) << label << ": " << client.error();
        EXPECT_EQ(head->status, get->status) << label;
        EXPECT_EQ(head->wire_body_bytes, 0u) << label;
        auto without_id = [](test::HttpHeaders headers) {
          std::erase_if(headers, [](const auto& h) { return h.first == "X-Request-Id"; });
          return headers;
        };
        EXPECT_EQ(without_id(head->headers), without_id(get->headers)) << label;
        const bool streamed = range == "from=0&to=60";
        EXPECT_EQ(get->header("Transfer-Encoding"), streamed ? "chunked" : "") << label;
        EXPECT_FALSE(get->header("ETag").empty()) << label;
      }
    }
  }
  // Byte for byte: a streamed HEAD's answer ends with its headers (no last chunk), and the
  // connection goes on.
  servertest::RawSocket raw(server->port());
  ASSERT_TRUE(raw.send_text(
      "HEAD /clips/cmu/02_01/frames?from=0&to=60&format=csv HTTP/1.1\r\nHost: x\r\n\r\n"));
  const std::string answer = raw.receive_until("\r\n\r\n", std::chrono::seconds(2)) +
                             raw.receive(std::chrono::milliseconds(200));
  EXPECT_EQ(servertest::status_of(answer), 200) << answer;
  EXPECT_NE(answer.find("Transfer-Encoding: chunked\r\n"), std::string::npos) << answer;
  EXPECT_EQ(answer.find("\r\n\r\n") + 4, answer.size()) << answer;
  ASSERT_TRUE(raw.send_text("GET /health HTTP/1.1\r\nHost: x\r\n\r\n"));
  EXPECT_EQ(servertest::status_of(raw.receive_until("}", std::chrono::seconds(2))), 200);

  // A streamed range's HEAD decodes nothing: the decoded tiles are not even looked up. Its GET
  // does look them up.
  auto tile_lookups = [&] {
    const std::string text = client.get("/metrics")->body;
    auto value = [&](const std::string& name) {
      const std::size_t at = text.find("\n" + name + " ");
      return at == std::string::npos ? -1.0 : std::stod(text.substr(at + name.size() + 2));
    };
    return value("mocarc_tile_cache_hits_total") + value("mocarc_tile_cache_misses_total");
  };
  const std::string fresh = "/clips/cmu/02_01/frames?from=200&to=260&format=csv";
  const double before = tile_lookups();
  ASSERT_GE(before, 0.0);
  ASSERT_EQ(client.request("HEAD", fresh)->status, 200);
  EXPECT_EQ(tile_lookups(), before);
  ASSERT_EQ(client.get(fresh)->status, 200);
  EXPECT_GT(tile_lookups(), before);
}

TEST_F(ServerTest, SearchAnswersWhatTheCommandPrints) {
  RunningServer server(options());
  auto client = server.client();
  auto res = client.get("/search?like=dash&top=2");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  const json body = json::parse(res->body);
  const CliRun cli =
      mocarc({"search", "--db", *db_, "--like", "dash", "--top", "2", "--json", "--explain"});
  ASSERT_EQ(cli.status, 0) << cli.err;
  const json printed = json::parse(cli.out);
  EXPECT_EQ(body["matches"], printed["matches"]);
  EXPECT_EQ(body["left_out"], printed["left_out"]);
  EXPECT_EQ(body["matches"].size(), 2u);
  auto range = client.get("/search?like=dash&from=5&to=15&top=1");
  ASSERT_TRUE(range);
  ASSERT_EQ(range->status, 200) << range->body;
  EXPECT_FALSE(json::parse(range->body)["query"]["whole_clip"].get<bool>());
  for (const auto& [path, status] :
       std::vector<std::pair<std::string, int>>{{"/search?like=nosuch", 404},
                                                {"/search?like=dash&top=0", 400},
                                                {"/search", 400},
                                                {"/search?like=dash&from=0&to=99999", 400},
                                                {"/search?like=dash&k=1", 400}}) {
    expect_error(client.get(path), status, path);
  }
}

TEST_F(ServerTest, BadRequestsGetTheir4xx) {
  RunningServer server(options());
  auto client = server.client();
  const std::string clip = "/clips/cmu/02_01";  // 344 frames
  const std::pair<std::string, int> cases[] = {
      {"/clips/nosuch", 404},
      {"/clips/nosuch/frames", 404},
      {"/clips/999999/frames?from=0&to=1", 404},
      {clip + "/frames?from=abc", 400},
      {clip + "/frames?from=-1&to=5", 400},
      {clip + "/frames?from=1.5", 400},
      {clip + "/frames?to=99999999999999999999", 400},
      {clip + "/frames?from=20&to=10", 400},
      {clip + "/frames?from=0&to=345", 416},
      {clip + "/frames?from=400", 416},
      {clip + "/frames?format=xml", 400},
      {clip + "/frames?from=0&from=1", 400},
      {clip + "/frames?form=1", 400},
      {clip + "?x=1", 400},
      {"/nosuch", 404},
      {"/clips/", 404},
      {"/health/x", 404},
      {"/clips/%zz", 400},
      {"/clips/%2", 400},
      {"/clips?min_frames=abc", 400},
      {"/clips?max_frames=-3", 400},
      {"/clips?min_frames=10&max_frames=5", 400},
      {"/clips?limit=1e3", 400},
      {"/clips?name=%5Bab", 400},
      {"/clips?colour=red", 400},
      {"/clips?collection=nosuch", 404},
      {"/report?x=1", 400},
      {"/report?top=many", 400},
      {"/report?clip=nosuch", 404},
      {"/clips/..%2F..%2Fetc%2Fpasswd", 404},
      {"/clips/../../etc/passwd/frames", 404},
  };
  for (const auto& [path, status] : cases) expect_error(client.get(path), status, path);
  expect_error(client.request("POST", "/clips", {{"Content-Type", "text/plain"}}, "x"), 405,
               "POST /clips");
  expect_error(client.request("DELETE", "/clips"), 405, "DELETE /clips");
  expect_error(client.request("PUT", "/clips/cmu/02_01", {}, "x"), 405, "PUT /clips/cmu/02_01");
  // The server is still fine after all of that.
  EXPECT_EQ(client.get("/health")->status, 200);
}

TEST_F(ServerTest, ReportIsTheCliReport) {
  RunningServer server(options());
  auto res = server.client().get("/report");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  const CliRun report = mocarc({"report", "--db", *db_, "--json"});
  ASSERT_EQ(report.status, 0) << report.err;
  EXPECT_EQ(json::parse(res->body), json::parse(report.out));
  EXPECT_EQ(json::parse(res->body)["clips"], 4);

  auto options = server.client().get("/report?top=2&clip=dash");
  ASSERT_TRUE(options);
  ASSERT_EQ(options->status, 200) << options->body;
  const CliRun cli = mocarc({"report", "--db", *db_, "--json", "--top", "2", "--clip", "dash"});
  ASSERT_EQ(cli.status, 0) << cli.err;
  EXPECT_EQ(json::parse(options->body), json::parse(cli.out));
  EXPECT_NE(json::parse(options->body), json::parse(res->body));
}

TEST_F(ServerTest, MetricsCountRequestsAndCache) {
  RunningServer server(options());
  auto client = server.client();
  const std::string path = "/clips/cmu/05_01/frames?from=0&to=30&format=csv";
  for (int i = 0; i < 3; ++i) ASSERT_EQ(client.get(path)->status, 200);
  ASSERT_EQ(client.get("/clips/nosuch/frames")->status, 404);
  // A request is counted once its last byte is written, which may be after the client has it.
  for (int i = 0; i < 200 && (server->metrics().requests(Endpoint::kFrames, 200) < 3 ||
                              server->metrics().requests(Endpoint::kFrames, 404) < 1);
       ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  auto res = client.get("/metrics");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200);
  EXPECT_EQ(res->header("Content-Type").rfind("text/plain", 0), 0u);
  const std::string& text = res->body;
  auto value_of = [&](const std::string& series) -> double {
    const std::size_t at = text.find("\n" + series + " ");
    if (at == std::string::npos) return -1;
    return std::stod(text.substr(at + series.size() + 2));
  };
  EXPECT_EQ(
      value_of("mocarc_http_requests_total{endpoint=\"/clips/{clip}/frames\",status=\"200\"}"), 3);
  EXPECT_EQ(
      value_of("mocarc_http_requests_total{endpoint=\"/clips/{clip}/frames\",status=\"404\"}"), 1);
  EXPECT_EQ(value_of("mocarc_clip_cache_misses_total"), 1);
  EXPECT_EQ(value_of("mocarc_clip_cache_hits_total"), 2);
  EXPECT_GE(value_of("mocarc_tile_cache_misses_total"), 1);
  EXPECT_GE(value_of("mocarc_tile_cache_hits_total"), 2);
  EXPECT_GT(value_of("mocarc_tile_cache_bytes"), 30 * 31 * 32);
  EXPECT_EQ(value_of("mocarc_decoded_frames_total"), 90);
  EXPECT_GT(value_of("mocarc_decode_seconds_total"), 0);
  EXPECT_EQ(
      value_of("mocarc_http_request_duration_seconds_count{endpoint=\"/clips/{clip}/frames\"}"), 4);
  EXPECT_EQ(
      value_of("mocarc_http_request_duration_seconds_bucket{endpoint=\"/clips/{clip}/frames\","
               "le=\"+Inf\"}"),
      4);
  EXPECT_GT(value_of("mocarc_http_response_body_bytes_total{endpoint=\"/clips/{clip}/frames\"}"),
            3 * 30 * 96);
  EXPECT_EQ(server->metrics().requests(Endpoint::kFrames, 200), 3u);
}

TEST_F(ServerTest, ConcurrentClientsGetTheSameBytes) {
  RunningServer server(options());
  const std::string expected =
      mocarc({"extract", "--db", *db_, "cmu/05_01", "--frames", "100:220", "--format", "json"}).out;
  std::atomic<int> mismatches{0}, done{0};
  std::vector<std::thread> clients;
  for (int t = 0; t < 4; ++t) {
    clients.emplace_back([&] {
      auto client = server.client();
      for (int i = 0; i < 20; ++i) {
        auto res = client.get("/clips/cmu/05_01/frames?from=100&to=220&format=json");
        if (!res || res->status != 200 || res->body != expected) ++mismatches;
        ++done;
      }
    });
  }
  for (auto& t : clients) t.join();
  EXPECT_EQ(done, 80);
  EXPECT_EQ(mismatches, 0);
}

// An ingest commits clips while clients list and fetch them: every clip listed is whole (its
// frames decode to its frame count), and the count only grows.
TEST_F(ServerTest, QueriesDuringAnIngestSeeOnlyCompleteClips) {
  test::TempDir dir;
  const fs::path src = dir / "src";
  fs::create_directories(src);
  const int copies = 12;
  for (int i = 0; i < copies; ++i) {
    fs::copy_file(test::data_file(i % 2 ? "05_01.bvh" : "dataset-1_walk_normal_002.bvh"),
                  src / ("take_" + std::to_string(i) + ".bvh"));
  }
  const std::string db = (dir / "live.db").string();
  {  // the server needs an archive to open: start with one clip
    const CliRun first =
        mocarc({"ingest", "--db", db, test::data_file("dataset-1_dash_normal_001.bvh").string()});
    ASSERT_EQ(first.status, 0) << first.err;
  }
  ServerOptions o = options();
  o.db_path = db;
  RunningServer server(o);

  std::atomic<bool> ingest_done{false};
  service::IngestSummary summary;
  std::thread writer([&] {
    auto archive = store::Archive::open(db);
    ASSERT_TRUE(archive.ok()) << archive.error().message;
    service::IngestOptions ingest_options;
    ingest_options.jobs = 1;
    summary = service::ingest(**archive, {src.string()}, ingest_options);
    ingest_done = true;
  });

  auto client = server.client();
  std::size_t seen = 0, checked = 0;
  int rounds = 0;
  bool last_round = false;
  while (!last_round) {
    last_round = ingest_done;  // one more pass after the ingest has finished
    ++rounds;
    auto res = client.get("/clips");
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 200) << res->body;
    const json clips = json::parse(res->body)["clips"];
    EXPECT_GE(clips.size(), seen) << "a clip disappeared";
    seen = clips.size();
    for (const auto& c : clips) {
      const std::string path =
          "/clips/" + std::to_string(c["id"].get<std::int64_t>()) + "/frames?format=csv";
      auto frames = client.get(path);
      ASSERT_TRUE(frames) << path;
      ASSERT_EQ(frames->status, 200) << path << ": " << frames->body;
      const auto rows = std::count(frames->body.begin(), frames->body.end(), '\n');
      EXPECT_EQ(rows, c["frames"].get<std::int64_t>() + 1) << path;  // the header row, then frames
      ++checked;
    }
  }
  writer.join();
  EXPECT_EQ(summary.failed, 0);
  EXPECT_EQ(seen, static_cast<std::size_t>(copies + 1));
  EXPECT_GT(checked, seen) << "the test should overlap the ingest";
  EXPECT_GT(rounds, 1);
}

TEST_F(ServerTest, ServesHttpsWithACertificateTheTestMade) {
  test::write_self_signed_certificate((*dir_ / "cert.pem").string(), (*dir_ / "key.pem").string());
  ServerOptions o = options();
  o.tls_cert_path = (*dir_ / "cert.pem").string();
  o.tls_key_path = (*dir_ / "key.pem").string();
  RunningServer server(o);
  EXPECT_EQ(server->url(), "https://127.0.0.1:" + std::to_string(server->port()));
  test::HttpClientOptions tls;
  tls.tls = true;
  tls.ca_file = o.tls_cert_path;
  auto client = server.client(tls);
  auto health = client.get("/health");
  ASSERT_TRUE(health) << client.error();
  EXPECT_EQ(health->status, 200);
  const std::string path = "/clips/cmu/02_01/frames?from=5&to=60&format=csv";
  auto range = client.get(path, {{"Accept-Encoding", "br"}});
  ASSERT_TRUE(range) << client.error();
  EXPECT_EQ(range->header("Content-Encoding"), "br");
  EXPECT_EQ(
      range->body,
      mocarc({"extract", "--db", *db_, "cmu/02_01", "--frames", "5:60", "--format", "csv"}).out);
  // An answer after which the server closes ends the TLS session with close_notify.
  auto last = client.get("/health", {{"Connection", "close"}});
  ASSERT_TRUE(last) << client.error();
  EXPECT_EQ(last->header("Connection"), "close");
  EXPECT_TRUE(last->tls_close_notify);
  // Plain HTTP to the TLS port gets no answer; the server goes on.
  test::HttpClientOptions quick;
  quick.timeout = std::chrono::milliseconds(2000);
  EXPECT_FALSE(server.client(quick).get("/health"));
  EXPECT_EQ(client.get("/health")->status, 200);
  o.tls_key_path = (*dir_ / "cert.pem").string();  // not a key
  auto bad = Server::bind(o);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("cert.pem"), std::string::npos) << bad.error().message;
}

// numpy reads the npy answer as it is, and it equals the CSV (channels) and the JSON (positions)
// within float32 rounding.
TEST_F(ServerTest, NumpyLoadsNpyRangesEqualToCsvAndJson) {
  if (std::system("/usr/bin/python3 -c 'import numpy' 2>/dev/null") != 0) {
    GTEST_SKIP() << "/usr/bin/python3 cannot import numpy (Debian's python3-numpy)";
  }
  RunningServer server(options());
  auto client = server.client();
  const std::string range = "/clips/cmu/05_01/frames?from=100&to=160";
  auto npy = client.get(range + "&format=npy");
  auto csv = client.get(range + "&format=csv");
  auto positions = client.get(range + "&format=npy&values=positions");
  auto doc = client.get(range + "&format=json&values=positions");
  ASSERT_TRUE(npy && csv && positions && doc);
  ASSERT_EQ(npy->status, 200) << npy->body;
  ASSERT_EQ(positions->status, 200) << positions->body;
  const std::string names = npy->header("X-Mocarc-Channels");
  EXPECT_EQ(names, csv->body.substr(6, csv->body.find('\n') - 6)) << "not CSV's columns";
  EXPECT_FALSE(positions->header("X-Mocarc-Points").empty());
  test::write_text(*dir_ / "c.npy", npy->body);
  test::write_text(*dir_ / "c.csv", csv->body);
  test::write_text(*dir_ / "p.npy", positions->body);
  test::write_text(*dir_ / "p.json", doc->body);
  test::write_text(*dir_ / "check.py", R"(
import json, sys, numpy as np
d = sys.argv[1]
c = np.load(d + '/c.npy')
rows = np.loadtxt(d + '/c.csv', delimiter=',', skiprows=1)
assert c.dtype == np.float32 and c.shape == (60, rows.shape[1] - 1), (c.dtype, c.shape)
# CSV holds 6 decimals (at most 5e-7 off), npy float32 (a relative 6e-8).
gap = np.abs(c - rows[:, 1:])
assert (gap <= 5e-7 + 1e-7 * np.abs(rows[:, 1:])).all(), ('channels differ from the CSV', gap.max())
p = np.load(d + '/p.npy')
doc = json.load(open(d + '/p.json'))
want = np.array([f['positions'] for f in doc['frames']])
assert p.dtype == np.float32 and p.shape == want.shape and p.shape[2] == 3, (p.shape, want.shape)
err = np.abs(p - want)
assert (err <= 1e-6 + 1e-6 * np.abs(want)).all(), err.max()
print('ok', c.shape, p.shape)
)");
  const std::string command = "/usr/bin/python3 " + (*dir_ / "check.py").string() + " " +
                              dir_->path().string() + " > " + (*dir_ / "check.out").string() +
                              " 2>&1";
  EXPECT_EQ(std::system(command.c_str()), 0) << test::read_text(*dir_ / "check.out");
  // values= with a format that holds channels only, or a value that is not one.
  EXPECT_EQ(client.get(range + "&format=csv&values=positions")->status, 400);
  EXPECT_EQ(client.get(range + "&format=npy&values=angles")->status, 400);
}

TEST_F(ServerTest, MissingArchiveAndBadOptionsAreRefused) {
  ServerOptions o = options();
  o.db_path = (*dir_ / "missing.db").string();
  auto missing = Server::bind(o);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  EXPECT_FALSE(fs::exists(o.db_path)) << "serve must not create an archive";

  o = options();
  o.threads = -1;
  auto bad_threads = Server::bind(o);
  ASSERT_FALSE(bad_threads.ok());
  EXPECT_EQ(bad_threads.error().code, ErrorCode::kUsage);

  RunningServer first(options());
  o = options();
  o.port = first->port();
  auto taken = Server::bind(o);
  ASSERT_FALSE(taken.ok());
  EXPECT_NE(taken.error().message.find(std::to_string(first->port())), std::string::npos)
      << taken.error().message;
}

TEST_F(ServerTest, StopBeforeRunReturnsAtOnce) {
  auto server = Server::bind(options());
  ASSERT_TRUE(server.ok()) << server.error().message;
  (*server)->stop();
  (*server)->run();  // must not block
  SUCCEED();
}

}  // namespace
}  // namespace mocarc::server
