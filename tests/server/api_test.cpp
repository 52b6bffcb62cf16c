// The API's routes for the web page and the catalogue, on server::Api directly (no HTTP
// library), over an archive ingested from tests/data: the redirect, the page's shell, /models,
// /clips?sort= and /health's frame formats.
#include "server/api.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "app.h"
#include "server/request_params.h"
#include "support/test_support.h"

namespace mocarc::server {
namespace {

using nlohmann::json;

class ApiTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir;
    db_ = new std::string((*dir_ / "a.db").string());
    const std::string walk = test::data_file("dataset-1_walk_normal_002.bvh").string();
    const std::string dash = test::data_file("dataset-1_dash_normal_001.bvh").string();
    const char* argv[] = {"mocarc", "ingest", "--db", db_->c_str(), walk.c_str(), dash.c_str()};
    std::ostringstream out, err;
    ASSERT_EQ(cli::run(6, argv, out, err), 0) << err.str();
  }
  static void TearDownTestSuite() {
    delete db_;
    delete dir_;
  }
  void SetUp() override {
    auto pool = ArchivePool::open(*db_);
    ASSERT_TRUE(pool.ok()) << pool.error().message;
    pool_ = std::move(*pool);
    api_ = std::make_unique<Api>(*pool_, heads_, tiles_, metrics_, std::int64_t{1} << 18);
  }

  ApiResponse get(const std::string& target, const QueryParams& params = {},
                  const std::string& if_none_match = "") {
    return api_->handle(ApiRequest{target, params, if_none_match});
  }
  static std::string header(const ApiResponse& r, const std::string& name) {
    for (const auto& [key, value] : r.headers) {
      if (key == name) return value;
    }
    return "";
  }

  static test::TempDir* dir_;
  static std::string* db_;
  std::unique_ptr<ArchivePool> pool_;
  ClipCache heads_{std::size_t{1} << 20};
  TileCache tiles_{std::size_t{1} << 20};
  ServerMetrics metrics_;
  std::unique_ptr<Api> api_;
};

test::TempDir* ApiTest::dir_ = nullptr;
std::string* ApiTest::db_ = nullptr;

TEST(AnsweredInline, OnlyWhatIsQuickFromTheRequestLineAlone) {
  auto inline_at = [](std::string_view method, std::string_view target, std::int64_t max = 128) {
    const QueryParams params = parse_query(target);
    return answered_inline(ApiRequest{.target = target, .params = params, .method = method}, max);
  };
  for (const char* quick :
       {"/health", "/metrics", "/ui/", "/ui/assets/app-X.js", "/ui/clips/3",
        "/clips/3/frames?from=0&to=24", "/clips/cmu/07_01/frames?from=10&to=138",
        "/clips/3/frames?to=24&from=24&format=npy"}) {
    EXPECT_TRUE(inline_at("GET", quick)) << quick;
    EXPECT_TRUE(inline_at("HEAD", quick)) << quick;
  }
  for (const char* slow :
       {"/clips", "/clips/3", "/report", "/search?like=3", "/models/1", "/clips/3/frames",
        "/clips/3/frames?from=0", "/clips/3/frames?to=24", "/clips/3/frames?from=0&to=129",
        "/clips/3/frames?from=24&to=0", "/clips/3/frames?from=-1&to=20",
        "/clips/3/frames?from=a&to=20", "/clips/frames?from=0&to=1", "/healthz", "/nothing"}) {
    EXPECT_FALSE(inline_at("GET", slow)) << slow;
  }
  EXPECT_FALSE(inline_at("PUT", "/health"));
  EXPECT_FALSE(inline_at("DELETE", "/clips/3/frames?from=0&to=1"));
  EXPECT_FALSE(inline_at("GET", "/health", 0));
  EXPECT_FALSE(inline_at("GET", "/clips/3/frames?from=0&to=24", 0));
}

TEST_F(ApiTest, TheRootAndUiRedirectToThePage) {
  for (const char* target : {"/", "/ui", "/?x=1"}) {
    const ApiResponse r = get(target);
    EXPECT_EQ(r.status, 302) << target;
    EXPECT_EQ(header(r, "Location"), "/ui/") << target;
  }
}

TEST_F(ApiTest, PagePathsAnswerTheShellWithItsPolicy) {
  for (const char* target : {"/ui/", "/ui/clips/dataset-1_dash_normal_001", "/ui/report?x=1"}) {
    const ApiResponse r = get(target, {{"x", "1"}});
    EXPECT_EQ(r.status, 200) << target;
    EXPECT_EQ(r.content_type, "text/html; charset=utf-8") << target;
    EXPECT_EQ(header(r, "Content-Security-Policy"), kWebContentSecurityPolicy) << target;
    EXPECT_FALSE(header(r, "ETag").empty()) << target;
  }
  const ApiResponse shell = get("/ui/");
  EXPECT_EQ(get("/ui/", {}, header(shell, "ETag")).status, 304);
  EXPECT_EQ(get("/ui/assets/nothing-here.js").status, 404);
}

TEST_F(ApiTest, ModelsNameTheClipsThatUseThem) {
  const json clip = json::parse(get("/clips/dataset-1_walk_normal_002").body);
  std::int64_t model_id = -1;
  for (const auto& s : clip["segments"]) {
    if (!s["model"].is_null()) model_id = s["model"]["id"].get<std::int64_t>();
  }
  if (model_id < 0) GTEST_SKIP() << "the codec gave this clip no pose model";
  const ApiResponse r = get("/models/" + std::to_string(model_id));
  ASSERT_EQ(r.status, 200) << r.body;
  const json model = json::parse(r.body);
  EXPECT_EQ(model["id"], model_id);
  bool named = false;
  for (const auto& c : model["clips"]) named = named || c["id"] == clip["id"];
  EXPECT_TRUE(named) << r.body;
  EXPECT_GE(model["segments"].get<int>(), 1);
  EXPECT_EQ(get("/models/" + std::to_string(model_id + 1000)).status, 404);
  EXPECT_EQ(get("/models/abc").status, 404);
  EXPECT_EQ(get("/models/1", {{"x", "1"}}).status, 400);
}

TEST_F(ApiTest, ClipsSortBeforeTheyArePaged) {
  const json all = json::parse(get("/clips", {{"sort", "-frames"}}).body);
  ASSERT_EQ(all["clips"].size(), 2u);
  EXPECT_GE(all["clips"][0]["frames"].get<int>(), all["clips"][1]["frames"].get<int>());
  const json ascending = json::parse(get("/clips", {{"sort", "frames"}, {"limit", "1"}}).body);
  ASSERT_EQ(ascending["clips"].size(), 1u);
  EXPECT_EQ(ascending["total"], 2);
  EXPECT_EQ(ascending["clips"][0]["id"], all["clips"][1]["id"]);
  const json second =
      json::parse(get("/clips", {{"sort", "frames"}, {"limit", "1"}, {"offset", "1"}}).body);
  EXPECT_EQ(second["clips"][0]["id"], all["clips"][0]["id"]);
  const ApiResponse bad = get("/clips", {{"sort", "size"}});
  EXPECT_EQ(bad.status, 400);
  EXPECT_NE(bad.body.find("stored_bytes"), std::string::npos) << bad.body;
}

TEST_F(ApiTest, HealthListsTheFrameFormats) {
  const json health = json::parse(get("/health").body);
  ASSERT_TRUE(health["frame_formats"].is_array());
  for (const char* f : {"bvh", "csv", "json"}) {
    EXPECT_NE(std::find(health["frame_formats"].begin(), health["frame_formats"].end(), f),
              health["frame_formats"].end())
        << f;
  }
}

}  // namespace
}  // namespace mocarc::server
