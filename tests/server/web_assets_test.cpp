#include "server/web_assets.h"

#include <gtest/gtest.h>

#include "support/test_support.h"

namespace mocarc::server {
namespace {

std::string header(const WebAnswer& answer, const std::string& name) {
  for (const auto& [key, value] : answer.headers) {
    if (key == name) return value;
  }
  return "";
}

// A built page in a folder, as web/build.mjs writes one.
class WebFolderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::filesystem::create_directories(root() / "assets");
    test::write_text(root() / "index.html", "<!doctype html><title>shell</title>");
    test::write_text(root() / "assets" / "app-ABC123.js", "console.log(1);");
    test::write_text(root() / "secret.txt", "SECRET-CONTENT");
    test::write_text(dir_ / "outside.js", "OUTSIDE-CONTENT");
  }
  std::filesystem::path root() const { return dir_ / "page"; }
  test::TempDir dir_;
};

TEST_F(WebFolderTest, EveryPagePathIsTheShell) {
  const WebAssets web = WebAssets::folder(root().string());
  for (const char* path : {"/ui/", "/ui/clips/cmu/07_01", "/ui/report", "/ui/nothing"}) {
    const WebAnswer answer = web.answer(path, "");
    EXPECT_EQ(answer.status, 200) << path;
    EXPECT_EQ(answer.body, "<!doctype html><title>shell</title>") << path;
    EXPECT_EQ(answer.content_type, "text/html; charset=utf-8") << path;
    EXPECT_EQ(header(answer, "Cache-Control"), "no-cache") << path;
    EXPECT_EQ(header(answer, "Content-Security-Policy"), kWebContentSecurityPolicy) << path;
    EXPECT_EQ(header(answer, "X-Content-Type-Options"), "nosniff") << path;
  }
}

TEST_F(WebFolderTest, ThePlayersPagesGetThePlayersShellWhenThereIsOne) {
  test::write_text(root() / "player.html", "<!doctype html><title>player shell</title>");
  const WebAssets web = WebAssets::folder(root().string());
  for (const char* path : {"/ui/clips/12", "/ui/clips/cmu/07_01"}) {
    const WebAnswer answer = web.answer(path, "");
    EXPECT_EQ(answer.status, 200) << path;
    EXPECT_EQ(answer.body, "<!doctype html><title>player shell</title>") << path;
    EXPECT_EQ(header(answer, "Content-Security-Policy"), kWebContentSecurityPolicy) << path;
  }
  for (const char* path : {"/ui/", "/ui/report", "/ui/clipsX", "/ui/player.html"}) {
    EXPECT_EQ(web.answer(path, "").body, "<!doctype html><title>shell</title>") << path;
  }
}

TEST_F(WebFolderTest, AssetsHaveTheirTypeAndAnETagThatAnswers304) {
  const WebAssets web = WebAssets::folder(root().string());
  const WebAnswer answer = web.answer("/ui/assets/app-ABC123.js", "");
  ASSERT_EQ(answer.status, 200);
  EXPECT_EQ(answer.body, "console.log(1);");
  EXPECT_EQ(answer.content_type, "text/javascript; charset=utf-8");
  const std::string etag = header(answer, "ETag");
  ASSERT_EQ(etag.size(), 18u);  // a quoted 64-bit hash
  const WebAnswer again = web.answer("/ui/assets/app-ABC123.js", "\"other\", " + etag);
  EXPECT_EQ(again.status, 304);
  EXPECT_TRUE(again.body.empty());
  EXPECT_EQ(header(again, "ETag"), etag);
  // A folder's files change under the same name: revalidated, never kept.
  EXPECT_EQ(header(answer, "Cache-Control"), "no-cache");
  EXPECT_EQ(web.answer("/ui/assets/app-ABC123.js", "\"other\"").status, 200);
}

TEST_F(WebFolderTest, NoRequestLeavesTheAssetsFolder) {
  const WebAssets web = WebAssets::folder(root().string());
  for (const char* path :
       {"/ui/assets/../secret.txt", "/ui/assets/../../outside.js", "/ui/assets/.hidden",
        "/ui/assets/", "/ui/assets//app-ABC123.js", "/ui/assets/app-ABC123.js/",
        "/ui/assets/a b.js", "/ui/assets/missing.js"}) {
    const WebAnswer answer = web.answer(path, "");
    EXPECT_EQ(answer.status, 404) << path;
    EXPECT_EQ(answer.body.find("OUTSIDE-CONTENT"), std::string::npos) << path;
    EXPECT_EQ(answer.body.find("SECRET-CONTENT"), std::string::npos) << path;
  }
}

TEST(WebContentType, ByExtension) {
  EXPECT_EQ(web_content_type("index.html"), "text/html; charset=utf-8");
  EXPECT_EQ(web_content_type("assets/app-X.css"), "text/css; charset=utf-8");
  EXPECT_EQ(web_content_type("a.svg"), "image/svg+xml");
  EXPECT_EQ(web_content_type("a.bin"), "application/octet-stream");
}

TEST(WebContentSecurityPolicy, AllowsOnlyTheOwnOrigin) {
  const std::string csp = kWebContentSecurityPolicy;
  EXPECT_NE(csp.find("default-src 'self'"), std::string::npos);
  for (const char* loose : {"unsafe-inline", "unsafe-eval", "http:", "https:", "data:", "*"}) {
    EXPECT_EQ(csp.find(loose), std::string::npos) << loose;
  }
}

TEST(EmbeddedWebAssets, HoldTheBuiltPageWithImmutableHashedAssets) {
  const WebAssets web;
  if (embedded_web_files().empty()) {
    GTEST_SKIP()
        << "this build embeds no page (web/node_modules was missing: run scripts/setup.sh)";
  }
  ASSERT_TRUE(web.has_page());
  const WebAnswer shell = web.answer("/ui/", "");
  ASSERT_EQ(shell.status, 200);
  const std::size_t at = shell.body.find("/ui/assets/");
  ASSERT_NE(at, std::string::npos) << shell.body;
  const std::string asset = shell.body.substr(at, shell.body.find('"', at) - at);
  const WebAnswer script = web.answer(asset, "");
  ASSERT_EQ(script.status, 200) << asset;
  EXPECT_EQ(header(script, "Cache-Control"), "public, max-age=31536000, immutable");
  EXPECT_EQ(header(shell, "Cache-Control"), "no-cache");
  // The player's shell preloads the player's chunk (with three.js), which the other does not.
  const WebAnswer player = web.answer("/ui/clips/1", "");
  ASSERT_EQ(player.status, 200);
  EXPECT_NE(player.body.find("rel=\"modulepreload\" href=\"/ui/assets/player-"), std::string::npos)
      << player.body;
  EXPECT_EQ(shell.body.find("/ui/assets/player-"), std::string::npos) << shell.body;
  std::size_t total = 0;
  for (const EmbeddedWebFile& f : embedded_web_files()) total += f.size;
  EXPECT_LE(total, std::size_t{2} << 20);
}

}  // namespace
}  // namespace mocarc::server
