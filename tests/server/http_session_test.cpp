// Clients that misbehave, on purpose, each against a live server (server/http_session.h): in
// every case the server keeps answering the others, never crashes, and never answers 500 for
// bad input. Timeouts are made short so that the tests take seconds.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <nlohmann/json.hpp>

#include "server/running_server.h"
#include "support/test_support.h"

namespace mocarc::server {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
using servertest::mocarc;
using servertest::RawSocket;
using servertest::RunningServer;
using servertest::status_of;

class HostileClientTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir;
    db_ = new std::string((*dir_ / "a.db").string());
    ASSERT_EQ(mocarc({"ingest", "--db", *db_, test::data_file("02_01.bvh").string(),
                      test::data_file("05_01.bvh").string()})
                  .status,
              0);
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
    o.workers = 2;
    o.limits.header_timeout = 400ms;
    o.limits.idle_timeout = 2s;
    o.limits.max_header_bytes = 4096;
    o.limits.max_body_bytes = 64 * 1024;
    return o;
  }
  // Another client is answered at once.
  static void expect_others_served(RunningServer& server) {
    const auto start = Clock::now();
    auto health = server.client().get("/health");
    ASSERT_TRUE(health);
    EXPECT_EQ(health->status, 200);
    EXPECT_LT(Clock::now() - start, 300ms) << "another client waited";
  }

  static test::TempDir* dir_;
  static std::string* db_;
};

test::TempDir* HostileClientTest::dir_ = nullptr;
std::string* HostileClientTest::db_ = nullptr;

TEST_F(HostileClientTest, HalfSentRequestIsCutOffAfterTheHeaderTimeout) {
  RunningServer server(options());
  RawSocket half(server->port());
  ASSERT_TRUE(half.connected());
  ASSERT_TRUE(half.send_text("GET /health HTTP/1.1\r\nHost: x\r\n"));  // no blank line
  expect_others_served(server);
  bool closed = false;
  const auto start = Clock::now();
  const std::string answer = half.receive(3s, &closed);
  EXPECT_TRUE(closed) << "the half-sent request's connection is still open";
  EXPECT_LT(Clock::now() - start, 1500ms);
  EXPECT_EQ(status_of(answer), 0) << answer;  // cut off, not answered
}

TEST_F(HostileClientTest, SlowlorisTrickleIsCutOffThoughBytesKeepComing) {
  RunningServer server(options());
  std::vector<std::unique_ptr<RawSocket>> trickles;
  for (int i = 0; i < 20; ++i) trickles.push_back(std::make_unique<RawSocket>(server->port()));
  const std::string request = "GET /health HTTP/1.1\r\nHost: x\r\nX-Slow: aaaaaaaaaaaaaaaa\r\n\r\n";
  const auto start = Clock::now();
  std::size_t sent = 0;
  bool all_closed = false;
  while (!all_closed && Clock::now() - start < 3s) {
    all_closed = true;
    for (auto& t : trickles) {
      if (!t) continue;
      bool closed = false;
      t->receive(1ms, &closed);
      if (closed || !t->send_text(std::string(1, request[sent % (request.size() - 4)]))) {
        t.reset();
      } else {
        all_closed = false;
      }
    }
    ++sent;
    if (sent == 3) expect_others_served(server);
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_TRUE(all_closed) << "trickling connections are still open after " << sent << " bytes";
  EXPECT_LT(Clock::now() - start, 2s);
  expect_others_served(server);
}

TEST_F(HostileClientTest, OversizedHeadersAndRequestLinesGet431) {
  RunningServer server(options());
  for (const std::string& request :
       {"GET /health HTTP/1.1\r\nHost: x\r\nX-Big: " + std::string(8000, 'a') + "\r\n\r\n",
        "GET /clips/" + std::string(8000, 'a') + " HTTP/1.1\r\nHost: x\r\n\r\n"}) {
    RawSocket raw(server->port());
    ASSERT_TRUE(raw.send_text(request));
    const std::string answer = raw.receive(2s);
    EXPECT_EQ(status_of(answer), 431) << answer.substr(0, 200);
    EXPECT_NE(answer.find("\"error\""), std::string::npos) << answer.substr(0, 400);
  }
  expect_others_served(server);
}

TEST_F(HostileClientTest, BodyPastTheCapGets413BeforeItIsRead) {
  RunningServer server(options());
  RawSocket raw(server->port());
  ASSERT_TRUE(
      raw.send_text("PUT /collections/default/clips/big HTTP/1.1\r\nHost: x\r\n"
                    "Content-Length: 10000000\r\n\r\n" +
                    std::string(1000, 'x')));
  const std::string answer = raw.receive(2s);
  EXPECT_EQ(status_of(answer), 413) << answer.substr(0, 300);
  // A chunked body that grows past the cap.
  RawSocket chunked(server->port());
  std::string body =
      "PUT /collections/default/clips/big HTTP/1.1\r\nHost: x\r\n"
      "Transfer-Encoding: chunked\r\n\r\n";
  for (int i = 0; i < 80; ++i) body += "400\r\n" + std::string(1024, 'x') + "\r\n";
  chunked.send_text(body);
  EXPECT_EQ(status_of(chunked.receive(2s)), 413);
  expect_others_served(server);
}

TEST_F(HostileClientTest, BodyWithoutContentLengthIsRefusedNot500) {
  RunningServer server(options());
  RawSocket put(server->port());
  ASSERT_TRUE(
      put.send_text("PUT /collections/default/clips/x HTTP/1.1\r\nHost: x\r\n\r\nHIERARCHY\n"));
  EXPECT_EQ(status_of(put.receive(2s)), 411);
  // A GET with body bytes and no length: the bytes are the next "request", which is malformed.
  RawSocket get(server->port());
  ASSERT_TRUE(get.send_text("GET /health HTTP/1.1\r\nHost: x\r\n\r\n\x01\x02garbage\r\n\r\n"));
  const std::string answers = get.receive_until("HTTP/1.1 400", 2s);
  EXPECT_EQ(status_of(answers), 200) << answers;
  EXPECT_NE(answers.find("HTTP/1.1 400"), std::string::npos) << answers;
  EXPECT_EQ(answers.find(" 500 "), std::string::npos) << answers;
  expect_others_served(server);
}

TEST_F(HostileClientTest, PipelinedRequestsAreAnsweredInOrder) {
  RunningServer server(options());
  RawSocket raw(server->port());
  std::string requests;
  const char* targets[] = {"/clips/02_01", "/nosuch", "/clips/05_01/frames?from=0&to=3&format=csv",
                           "/health"};
  for (const char* t : targets)
    requests += std::string("GET ") + t + " HTTP/1.1\r\nHost: x\r\n\r\n";
  ASSERT_TRUE(raw.send_text(requests));
  const std::string answers = raw.receive_until("\"status\":\"ok\"", 3s);
  std::vector<int> statuses;
  for (std::size_t at = answers.find("HTTP/1.1 "); at != std::string::npos;
       at = answers.find("HTTP/1.1 ", at + 1)) {
    statuses.push_back(std::atoi(answers.c_str() + at + 9));
  }
  EXPECT_EQ(statuses, (std::vector<int>{200, 404, 200, 200})) << answers;
  const std::size_t csv = answers.find("frame,");
  const std::size_t health = answers.find("\"status\":\"ok\"");
  EXPECT_TRUE(csv != std::string::npos && health != std::string::npos && csv < health);
}

TEST_F(HostileClientTest, ConnectionClosedMidResponseLeavesTheServerServing) {
  ServerOptions o = options();
  o.stream_above_values = 1000;  // every long range is streamed
  RunningServer server(o);
  for (int i = 0; i < 10; ++i) {
    RawSocket raw(server->port());
    ASSERT_TRUE(raw.send_text("GET /clips/05_01/frames?format=json HTTP/1.1\r\nHost: x\r\n\r\n"));
    raw.receive_until("\r\n\r\n", 2s);  // the headers, then gone
    raw.close_now();
  }
  expect_others_served(server);
  auto whole = server.client().get("/clips/05_01/frames?format=csv");
  ASSERT_TRUE(whole);
  EXPECT_EQ(whole->status, 200);
  EXPECT_EQ(whole->body, mocarc({"extract", "--db", *db_, "05_01", "--format", "csv"}).out);
}

TEST_F(HostileClientTest, NonUtf8AndNulInPathsAre4xx) {
  RunningServer server(options());
  auto client = server.client();
  for (const std::string& path :
       {std::string("/clips/%FF%FE"), std::string("/clips/a%00b"),
        std::string("/clips/a%00b/frames"), std::string("/clips/\xff\xfe"),
        std::string("/clips?name=%00"), std::string("/clips?name=%FF"), std::string("/%00"),
        std::string("/clips/02_01/frames?format=%00")}) {
    auto res = client.get(path);
    ASSERT_TRUE(res) << path;
    EXPECT_GE(res->status, 200) << path;
    EXPECT_LT(res->status, 500) << path << ": " << res->body;
    EXPECT_TRUE(nlohmann::json::accept(res->body)) << path << ": " << res->body;
  }
  // Raw bytes the parser refuses outright.
  RawSocket raw(server->port());
  const char with_nul[] = "GET /clips/a\0b HTTP/1.1\r\nHost: x\r\n\r\n";
  raw.send_text(std::string(with_nul, sizeof with_nul - 1));
  const int status = status_of(raw.receive(2s));
  EXPECT_TRUE(status == 400 || status == 404) << status;
  expect_others_served(server);
}

TEST_F(HostileClientTest, RangesOf2To31AreRefusedNotServed) {
  ServerOptions o = options();
  o.limits.max_range_values = 96 * 100;
  RunningServer server(o);
  auto client = server.client();
  const std::pair<std::string, int> cases[] = {
      {"/clips/02_01/frames?from=0&to=2147483648", 416},
      {"/clips/02_01/frames?from=2147483648", 416},
      {"/clips/02_01/frames?from=2147483647&to=2147483648", 416},
      {"/clips/02_01/frames?to=4294967296", 416},
      {"/clips/02_01/frames?to=9223372036854775807", 416},
      {"/clips/02_01/frames?to=9223372036854775808", 400},
      {"/clips/02_01/frames?from=0&to=101", 413},  // past --max-range-values
      {"/clips/02_01/frames?from=0&to=100", 200},
  };
  for (const auto& [path, status] : cases) {
    auto res = client.get(path);
    ASSERT_TRUE(res) << path;
    EXPECT_EQ(res->status, status) << path << ": " << res->body;
  }
}

TEST_F(HostileClientTest, AThousandIdleConnectionsDoNotStarveOthers) {
  rlimit files{};
  getrlimit(RLIMIT_NOFILE, &files);
  if (files.rlim_cur < 2200) {
    files.rlim_cur = std::min<rlim_t>(files.rlim_max, 4096);
    setrlimit(RLIMIT_NOFILE, &files);
  }
  if (files.rlim_cur < 2200)
    GTEST_SKIP() << "needs 2,200 open files, the limit is " << files.rlim_cur;
  ServerOptions o = options();
  o.limits.idle_timeout = 30s;
  RunningServer server(o);
  std::vector<std::unique_ptr<RawSocket>> idle;
  for (int i = 0; i < 1000; ++i) {
    idle.push_back(std::make_unique<RawSocket>(server->port()));
    ASSERT_TRUE(idle.back()->connected()) << i;
  }
  // Half of them have been served once and stay open (keep-alive); the rest never spoke.
  for (int i = 0; i < 500; ++i) {
    ASSERT_TRUE(idle[i]->send_text("GET /health HTTP/1.1\r\nHost: x\r\n\r\n"));
  }
  for (int i = 0; i < 500; ++i) EXPECT_EQ(status_of(idle[i]->receive_until("}", 2s)), 200) << i;
  for (int i = 0; i < 20; ++i) expect_others_served(server);
  auto range = server.client().get("/clips/02_01/frames?from=0&to=24&format=json");
  ASSERT_TRUE(range);
  EXPECT_EQ(range->status, 200);
}

TEST_F(HostileClientTest, ConnectionsPastTheLimitGet503AndTheRestAreServed) {
  ServerOptions o = options();
  o.limits.max_connections = 8;
  RunningServer server(o);
  std::vector<std::unique_ptr<RawSocket>> held;
  for (int i = 0; i < 8; ++i) {
    held.push_back(std::make_unique<RawSocket>(server->port()));
    ASSERT_TRUE(held.back()->send_text("GET /health HTTP/1.1\r\nHost: x\r\n\r\n"));
    EXPECT_EQ(status_of(held.back()->receive_until("}", 2s)), 200);
  }
  RawSocket extra(server->port());
  extra.send_text("GET /health HTTP/1.1\r\nHost: x\r\n\r\n");
  const std::string refused = extra.receive(2s);
  EXPECT_EQ(status_of(refused), 503) << refused;
  // A refused client that goes on sending its request after the 503 is read from, not reset:
  // the server drops what it sends until the client is done (or the refusal's deadline), so
  // that a client writing its body before it reads never loses the answer to a reset.
  RawSocket uploading(server->port());
  const std::string body(1 << 20, 'x');
  ASSERT_TRUE(uploading.send_text("PUT /clips/c/n HTTP/1.1\r\nHost: x\r\nContent-Length: " +
                                  std::to_string(body.size()) + "\r\n\r\n"));
  EXPECT_EQ(status_of(uploading.receive_until("}", 2s)), 503);
  EXPECT_TRUE(uploading.send_text(body));
  // The held ones still get answers; once one closes, a newcomer is let in.
  ASSERT_TRUE(held[0]->send_text("GET /health HTTP/1.1\r\nHost: x\r\n\r\n"));
  EXPECT_EQ(status_of(held[0]->receive_until("}", 2s)), 200);
  held.pop_back();
  std::this_thread::sleep_for(100ms);
  auto health = server.client().get("/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
}

// Over TLS too: past the limit, a 503 after the handshake. A client past the limit that never
// handshakes is let go within the header timeout; the held ones are served meanwhile.
TEST_F(HostileClientTest, TlsConnectionsPastTheLimitGet503AfterTheHandshake) {
  const std::string cert = (*dir_ / "cert.pem").string();
  const std::string key = (*dir_ / "key.pem").string();
  test::write_self_signed_certificate(cert, key);
  ServerOptions o = options();
  o.limits.max_connections = 2;
  o.limits.idle_timeout = 10s;
  o.tls_cert_path = cert;
  o.tls_key_path = key;
  RunningServer server(o);
  test::HttpClientOptions tls;
  tls.tls = true;
  tls.ca_file = cert;
  tls.timeout = 5s;
  std::vector<test::HttpClient> held;
  for (int i = 0; i < 2; ++i) {
    held.push_back(server.client(tls));
    auto res = held.back().get("/health");
    ASSERT_TRUE(res) << held.back().error();
    EXPECT_EQ(res->status, 200);
  }
  auto extra = server.client(tls);
  auto refused = extra.get("/health");
  ASSERT_TRUE(refused) << extra.error();
  EXPECT_EQ(refused->status, 503) << refused->body;
  EXPECT_EQ(refused->header("Connection"), "close");
  EXPECT_EQ(refused->header("Retry-After"), "1");
  EXPECT_TRUE(nlohmann::json::accept(refused->body)) << refused->body;
  EXPECT_TRUE(refused->tls_close_notify);

  RawSocket stalled(server->port());
  ASSERT_TRUE(stalled.connected());
  bool closed = false;
  const auto start = Clock::now();
  EXPECT_EQ(stalled.receive(3s, &closed), "");
  EXPECT_TRUE(closed);
  EXPECT_LT(Clock::now() - start, 1500ms) << "the header timeout is 400 ms";

  auto again = held[0].get("/health");
  ASSERT_TRUE(again) << held[0].error();
  EXPECT_EQ(again->status, 200);
  held.pop_back();
  std::this_thread::sleep_for(100ms);
  auto newcomer = server.client(tls);
  auto served = newcomer.get("/health");
  ASSERT_TRUE(served) << newcomer.error();
  EXPECT_EQ(served->status, 200);
}

TEST_F(HostileClientTest, StopDrainsRequestsInFlightAndClosesIdleOnes) {
  ServerOptions o = options();
  o.stream_above_values = 1000;
  auto bound = Server::bind(o);
  ASSERT_TRUE(bound) << bound.error().message;
  Server& server = **bound;
  std::thread runner([&] { server.run(); });
  RawSocket idle(server.port());
  ASSERT_TRUE(idle.send_text("GET /health HTTP/1.1\r\nHost: x\r\n\r\n"));
  EXPECT_EQ(status_of(idle.receive_until("}", 2s)), 200);
  // A long streamed answer in flight when stop() comes: it is finished whole.
  RawSocket busy(server.port());
  ASSERT_TRUE(busy.send_text("GET /clips/05_01/frames?format=json HTTP/1.1\r\nHost: x\r\n\r\n"));
  std::string answer = busy.receive_until("\r\n\r\n", 2s);
  server.stop();
  bool closed = false;
  answer += busy.receive(5s, &closed);
  runner.join();
  EXPECT_TRUE(closed);
  EXPECT_EQ(status_of(answer), 200);
  EXPECT_NE(answer.find("\r\n0\r\n\r\n"), std::string::npos) << "the streamed answer was cut short";
  bool idle_closed = false;
  idle.receive(1s, &idle_closed);
  EXPECT_TRUE(idle_closed);
  EXPECT_FALSE(RawSocket(server.port()).connected()) << "still accepting after stop()";
}

TEST_F(HostileClientTest, AccessLogHasALinePerRequestWithItsId) {
  ServerOptions o = options();
  o.access_log = (*dir_ / "access.log").string();
  std::string id;
  {
    RunningServer server(o);
    auto res = server.client().get("/clips/02_01/frames?from=0&to=2&format=csv");
    ASSERT_TRUE(res);
    id = res->header("X-Request-Id");
    EXPECT_FALSE(id.empty());
    server.client().get("/nosuch\xff");
  }
  const std::string log = test::read_text(o.access_log);
  // A line is written once its answer has gone, so the second request's may come first.
  const std::size_t at = log.find(" GET /clips/02_01/frames?from=0&to=2&format=csv 200 ");
  ASSERT_NE(at, std::string::npos) << log;
  const std::size_t line_start =
      log.rfind('\n', at) == std::string::npos ? 0 : log.rfind('\n', at) + 1;
  const std::string frames_line = log.substr(line_start, log.find('\n', at) - line_start);
  EXPECT_NE(frames_line.find(" 127.0.0.1:"), std::string::npos) << frames_line;
  EXPECT_NE(frames_line.find("us " + id), std::string::npos) << frames_line;
  EXPECT_NE(log.find("GET /nosuch%FF 404 "), std::string::npos) << log;
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 2) << log;
}

}  // namespace
}  // namespace mocarc::server
