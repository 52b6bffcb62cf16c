// Access tokens (server/access_tokens.h): the file's rules, and what a live server lets in.
#include "server/access_tokens.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "server/running_server.h"
#include "support/test_support.h"

namespace mocarc::server {
namespace {

using servertest::mocarc;
using servertest::RunningServer;

constexpr const char* kTokens =
    "# who may do what\n"
    "r-aaaaaaaaaaaaaaaaaaaa read  prometheus   # a comment\n"
    "\n"
    "w-bbbbbbbbbbbbbbbbbbbb write ingest-bot\n";

TEST(AccessTokens, ParsesScopesAndChecksBearerHeaders) {
  auto tokens = AccessTokens::parse(kTokens, "tokens");
  ASSERT_TRUE(tokens) << tokens.error().message;
  EXPECT_EQ(tokens->size(), 2u);
  auto read = tokens->check("Bearer r-aaaaaaaaaaaaaaaaaaaa");
  ASSERT_TRUE(read);
  EXPECT_EQ(read->scope, Scope::kRead);
  EXPECT_EQ(read->name, "prometheus");
  auto write = tokens->check("bearer w-bbbbbbbbbbbbbbbbbbbb");
  ASSERT_TRUE(write);
  EXPECT_EQ(write->scope, Scope::kWrite);
  EXPECT_FALSE(tokens->check(""));
  EXPECT_FALSE(tokens->check("Bearer "));
  EXPECT_FALSE(tokens->check("Bearer r-aaaaaaaaaaaaaaaaaaab"));
  EXPECT_FALSE(tokens->check("Bearer r-aaaaaaaaaaaaaaaaaaa"));
  EXPECT_FALSE(tokens->check("Basic r-aaaaaaaaaaaaaaaaaaaa"));
  EXPECT_TRUE(allows(Scope::kWrite, Scope::kRead));
  EXPECT_TRUE(allows(Scope::kRead, Scope::kRead));
  EXPECT_FALSE(allows(Scope::kRead, Scope::kWrite));
}

TEST(AccessTokens, MalformedFilesSayWhere) {
  const std::pair<std::string, std::string> cases[] = {
      {"r-aaaaaaaaaaaaaaaaaaaa read\n", "tokens:1: expected 'TOKEN SCOPE NAME'"},
      {"\nr-aaaaaaaaaaaaaaaaaaaa admin ana\n", "tokens:2: scope 'admin'"},
      {"short read ana\n", "tokens:1: the token is shorter"},
      {"r-aaaaaaaaaaaaaaaaaaaa read ana\nr-aaaaaaaaaaaaaaaaaaaa write ben\n",
       "tokens:2: the token of ben is also that of ana"},
      {"# nothing\n", "tokens: no tokens"},
  };
  for (const auto& [text, message] : cases) {
    auto tokens = AccessTokens::parse(text, "tokens");
    ASSERT_FALSE(tokens) << text;
    EXPECT_EQ(tokens.error().message.rfind(message, 0), 0u) << tokens.error().message;
    // The message never repeats a token.
    EXPECT_EQ(tokens.error().message.find("aaaaaaaa"), std::string::npos);
  }
}

class TokenServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    db_ = (dir_ / "a.db").string();
    ASSERT_EQ(mocarc({"ingest", "--db", db_, test::data_file("02_01.bvh").string()}).status, 0);
    test::write_text(dir_ / "tokens", kTokens);
  }
  ServerOptions options() const {
    ServerOptions o;
    o.db_path = db_;
    o.port = 0;
    o.threads = 1;
    o.tokens_path = (dir_ / "tokens").string();
    o.access_log = (dir_ / "access.log").string();
    return o;
  }
  test::TempDir dir_;
  std::string db_;
};

TEST_F(TokenServerTest, ReadsNeedATokenHealthDoesNot) {
  {
    RunningServer server(options());
    auto client = server.client();
    EXPECT_EQ(client.get("/health")->status, 200);
    auto anonymous = client.get("/clips");
    ASSERT_TRUE(anonymous);
    EXPECT_EQ(anonymous->status, 401);
    EXPECT_TRUE(nlohmann::json::parse(anonymous->body).contains("error"));
    EXPECT_EQ(client.get("/clips", {{"Authorization", "Bearer nope-nope-nope-nope"}})->status, 401);
    EXPECT_EQ(client.get("/metrics")->status, 401);
    for (const char* token : {"r-aaaaaaaaaaaaaaaaaaaa", "w-bbbbbbbbbbbbbbbbbbbb"}) {
      const test::HttpHeaders auth = {{"Authorization", std::string("Bearer ") + token}};
      EXPECT_EQ(client.get("/clips", auth)->status, 200) << token;
      EXPECT_EQ(client.get("/clips/02_01/frames?from=0&to=3", auth)->status, 200) << token;
      EXPECT_EQ(client.get("/metrics", auth)->status, 200) << token;
    }
  }
  const std::string log = test::read_text(dir_ / "access.log");
  EXPECT_NE(log.find("GET /clips 401"), std::string::npos) << log;
  EXPECT_EQ(log.find("aaaaaaaaaaaa"), std::string::npos) << "a token reached the log";
  EXPECT_EQ(log.find("bbbbbbbbbbbb"), std::string::npos) << "a token reached the log";
}

TEST_F(TokenServerTest, OpenMetricsLetsAScraperIn) {
  ServerOptions o = options();
  o.open_metrics = true;
  RunningServer server(o);
  auto client = server.client();
  EXPECT_EQ(client.get("/metrics")->status, 200);
  EXPECT_EQ(client.get("/clips")->status, 401);
}

TEST_F(TokenServerTest, NonLoopbackHostNeedsTokensOrNoAuth) {
  ServerOptions o = options();
  o.tokens_path.clear();
  o.host = "0.0.0.0";
  const Status refused = o.validate();
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, ErrorCode::kUsage);
  EXPECT_NE(refused.error().message.find("--tokens"), std::string::npos);
  EXPECT_EQ(mocarc({"serve", "--db", db_, "--host", "0.0.0.0", "--port", "0"}).status, 2);
  o.no_auth = true;
  EXPECT_TRUE(o.validate());
  o.no_auth = false;
  o.tokens_path = (dir_ / "tokens").string();
  EXPECT_TRUE(o.validate());
  for (const char* loopback : {"127.0.0.1", "::1", "localhost", "127.0.0.2"}) {
    o.tokens_path.clear();
    o.host = loopback;
    EXPECT_TRUE(o.validate()) << loopback;
  }
}

}  // namespace
}  // namespace mocarc::server
