// Uploads and removals through the API (server/clip_writer.h), against a live server: the
// answers of the issue (201, 200, 409, 400 with the position, 413, 403), the same record as
// `mocarc ingest` makes of the same file, reads going on during an upload, and a server killed
// during uploads leaving whole clips only.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <nlohmann/json.hpp>
#include <regex>

#include "server/running_server.h"
#include "support/test_support.h"

namespace mocarc::server {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace std::chrono_literals;
using servertest::mocarc;
using servertest::RunningServer;

class ClipWriterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    db_ = (dir_ / "a.db").string();
    ASSERT_EQ(
        mocarc({"ingest", "--db", db_, test::data_file("dataset-1_dash_normal_001.bvh").string()})
            .status,
        0);
  }
  ServerOptions options() const {
    ServerOptions o;
    o.db_path = db_;
    o.port = 0;
    o.threads = 2;
    o.workers = 2;
    o.limits.max_body_bytes = 4 << 20;
    return o;
  }
  static std::string bvh(const std::string& name) { return test::read_text(test::data_file(name)); }
  static std::optional<test::HttpResponse> put(test::HttpClient& client, const std::string& path,
                                               const std::string& body,
                                               test::HttpHeaders headers = {}) {
    return client.request("PUT", path, headers, body);
  }

  test::TempDir dir_;
  std::string db_;
};

TEST_F(ClipWriterTest, GoodSameChangedAndReplacedUploads) {
  RunningServer server(options());
  auto client = server.client();
  const std::string text = bvh("02_01.bvh");
  auto created = put(client, "/collections/studio/clips/walks/02_01?tolerance=0.01", text);
  ASSERT_TRUE(created);
  ASSERT_EQ(created->status, 201) << created->body;
  const json record = json::parse(created->body);
  EXPECT_EQ(record["name"], "walks/02_01");
  EXPECT_EQ(record["collection"], "studio");
  EXPECT_EQ(record["frames"], 344);
  EXPECT_EQ(created->header("Location"), "/clips/" + std::to_string(record["id"].get<int>()));

  // What `mocarc ingest` makes of the same file, with the same target.
  test::TempDir other;
  const std::string cli_db = (other / "b.db").string();
  ASSERT_EQ(mocarc({"ingest", "--db", cli_db, "--collection", "studio", "--tolerance", "0.01",
                    test::data_file("02_01.bvh").string()})
                .status,
            0);
  const json cli = json::parse(mocarc({"ls", "--db", cli_db, "--json"}).out)[0];
  // (Stored bytes differ by the lengths of the names and source paths the rows keep.)
  for (const char* key :
       {"frames", "channels", "max_err", "mean_err", "d", "codec", "error_target"}) {
    EXPECT_EQ(record[key], cli[key]) << key;
  }
  // Served like any other clip.
  auto frames = client.get("/clips/walks/02_01/frames?from=0&to=10&format=csv");
  ASSERT_TRUE(frames);
  EXPECT_EQ(
      frames->body,
      mocarc({"extract", "--db", cli_db, "02_01", "--frames", "0:10", "--format", "csv"}).out);

  auto same = put(client, "/collections/studio/clips/walks/02_01?tolerance=0.01", text);
  ASSERT_TRUE(same);
  EXPECT_EQ(same->status, 200) << same->body;
  EXPECT_EQ(json::parse(same->body)["id"], record["id"]);

  std::string changed = text;
  changed[changed.rfind('.') - 1] = changed[changed.rfind('.') - 1] == '1' ? '2' : '1';
  auto conflict = put(client, "/collections/studio/clips/walks/02_01", changed);
  ASSERT_TRUE(conflict);
  EXPECT_EQ(conflict->status, 409) << conflict->body;

  auto replaced = put(client, "/collections/studio/clips/walks/02_01?replace=1", changed);
  ASSERT_TRUE(replaced);
  EXPECT_EQ(replaced->status, 201) << replaced->body;
  EXPECT_NE(json::parse(replaced->body)["source_hash"], record["source_hash"]);

  auto removed = client.request("DELETE", "/clips/walks/02_01");
  ASSERT_TRUE(removed);
  EXPECT_EQ(removed->status, 200) << removed->body;
  EXPECT_EQ(client.get("/clips/walks/02_01")->status, 404);
  EXPECT_EQ(client.request("DELETE", "/clips/walks/02_01")->status, 404);
}

TEST_F(ClipWriterTest, MalformedFileGets400WithItsPosition) {
  RunningServer server(options());
  auto client = server.client();
  std::string text = bvh("02_01.bvh");
  text.resize(text.size() / 2);  // the last frame is cut short
  auto bad = put(client, "/collections/default/clips/take/cut", text);
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400) << bad->body;
  const std::string message = json::parse(bad->body)["error"];
  EXPECT_TRUE(std::regex_search(message, std::regex("^cut\\.bvh:[0-9]+:[0-9]+: "))) << message;
  // The same message as `mocarc ingest` gives for the same bytes.
  test::write_text(dir_ / "cut.bvh", text);
  const auto cli = mocarc({"ingest", "--db", db_, (dir_ / "cut.bvh").string()});
  EXPECT_NE(cli.err.find(message.substr(message.find(':'))), std::string::npos) << cli.err;
  EXPECT_EQ(client.get("/clips/take/cut")->status, 404) << "a bad upload left a clip";

  auto bad_param = put(client, "/collections/default/clips/x?tolerance=abc", bvh("02_01.bvh"));
  EXPECT_EQ(bad_param->status, 400);
  auto bad_units = put(client, "/collections/default/clips/x?units=furlongs", bvh("02_01.bvh"));
  EXPECT_EQ(bad_units->status, 400);
  auto unknown = put(client, "/collections/default/clips/x?colour=red", bvh("02_01.bvh"));
  EXPECT_EQ(unknown->status, 400);
}

TEST_F(ClipWriterTest, OversizedUploadGets413) {
  ServerOptions o = options();
  o.limits.max_body_bytes = 100'000;
  RunningServer server(o);
  auto client = server.client();
  auto big = put(client, "/collections/default/clips/big", bvh("05_01.bvh"));
  ASSERT_TRUE(big);
  EXPECT_EQ(big->status, 413) << big->body;
  auto health = server.client().get("/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
}

TEST_F(ClipWriterTest, AmcAndAsfAsAMultipartForm) {
  RunningServer server(options());
  auto client = server.client();
  const std::string boundary = "----mocarc-test-7d3";
  auto part = [&](const std::string& field, const std::string& file, const std::string& data) {
    return "--" + boundary + "\r\nContent-Disposition: form-data; name=\"" + field +
           "\"; filename=\"" + file + "\"\r\nContent-Type: application/octet-stream\r\n\r\n" +
           data + "\r\n";
  };
  const std::string body =
      part("asf", "dg.asf", test::read_text(test::data_file("fixtures/hdm05_dg.asf"))) +
      part("amc", "dg_06-03_03_120.amc",
           test::read_text(test::data_file("fixtures/hdm05_dg_06-03_03_120.amc"))) +
      "--" + boundary + "--\r\n";
  auto res = put(client, "/collections/hdm05/clips/dg/06-03?units=cmu", body,
                 {{"Content-Type", "multipart/form-data; boundary=" + boundary}});
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 201) << res->body;
  EXPECT_EQ(json::parse(res->body)["name"], "dg/06-03");
  auto missing = put(client, "/collections/hdm05/clips/dg/only-amc",
                     part("amc", "x.amc", "1\n") + "--" + boundary + "--\r\n",
                     {{"Content-Type", "multipart/form-data; boundary=" + boundary}});
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 400) << missing->body;
}

TEST_F(ClipWriterTest, ReadTokenIsRefusedAWriteTokenIsNot) {
  test::write_text(dir_ / "tokens",
                   "# token scope name\nreader-0123456789abcdef read ana\n"
                   "writer-0123456789abcdef write ben\n");
  ServerOptions o = options();
  o.tokens_path = (dir_ / "tokens").string();
  RunningServer server(o);
  auto client = server.client();
  const std::string path = "/collections/default/clips/02_01";
  auto anonymous = put(client, path, bvh("02_01.bvh"));
  ASSERT_TRUE(anonymous);
  EXPECT_EQ(anonymous->status, 401);
  EXPECT_EQ(anonymous->header("WWW-Authenticate"), "Bearer");
  auto reader =
      put(client, path, bvh("02_01.bvh"), {{"Authorization", "Bearer reader-0123456789abcdef"}});
  ASSERT_TRUE(reader);
  EXPECT_EQ(reader->status, 403) << reader->body;
  auto writer =
      put(client, path, bvh("02_01.bvh"), {{"Authorization", "Bearer writer-0123456789abcdef"}});
  ASSERT_TRUE(writer);
  EXPECT_EQ(writer->status, 201) << writer->body;
  auto reader_delete = client.request("DELETE", "/clips/02_01",
                                      {{"Authorization", "Bearer reader-0123456789abcdef"}});
  EXPECT_EQ(reader_delete->status, 403);
}

// An upload takes a while (encoding); reads on other connections go on meanwhile.
TEST_F(ClipWriterTest, ReadsGoOnDuringAnUpload) {
  RunningServer server(options());
  std::atomic<bool> uploaded{false};
  int upload_status = 0;
  std::thread uploader([&] {
    auto client = server.client();
    auto res = put(client, "/collections/default/clips/long", bvh("05_01.bvh"));
    upload_status = res ? res->status : -1;
    uploaded = true;
  });
  auto reader = server.client();
  int reads_during = 0;
  const auto start = std::chrono::steady_clock::now();
  while (!uploaded && std::chrono::steady_clock::now() - start < 60s) {
    auto res = reader.get("/clips/dataset-1_dash_normal_001/frames?from=0&to=5&format=json");
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 200);
    if (!uploaded) ++reads_during;
  }
  uploader.join();
  EXPECT_EQ(upload_status, 201);
  EXPECT_GT(reads_during, 5) << "reads waited for the upload";
}

// `mocarc serve` killed with SIGKILL while uploads are under way: the archive holds only whole
// clips (each decodes to its frame count) and verifies.
TEST_F(ClipWriterTest, KillDuringUploadsLeavesWholeClipsOnly) {
  int out_pipe[2];
  ASSERT_EQ(pipe(out_pipe), 0);
  const pid_t server_pid = fork();
  if (server_pid == 0) {
    dup2(out_pipe[1], 1);
    const int null_fd = open("/dev/null", O_WRONLY);
    dup2(null_fd, 2);
    close(out_pipe[0]);
    execl(test::mocarc_binary().c_str(), "mocarc", "serve", "--db", db_.c_str(), "--port", "0",
          "--threads", "2", static_cast<char*>(nullptr));
    _exit(127);
  }
  close(out_pipe[1]);
  std::string line;
  char ch = 0;
  while (line.find('\n') == std::string::npos && read(out_pipe[0], &ch, 1) == 1) line += ch;
  std::smatch match;
  ASSERT_TRUE(std::regex_search(line, match, std::regex(":([0-9]+) with"))) << line;
  const int port = std::stoi(match[1]);
  std::atomic<int> created{0};
  std::thread uploads([&] {
    test::HttpClient client("127.0.0.1", port);
    const std::string text = bvh("05_01.bvh");
    for (int i = 0; i < 50; ++i) {
      auto res =
          client.request("PUT", "/collections/default/clips/copy_" + std::to_string(i), {}, text);
      if (!res) return;  // the server is gone
      if (res->status == 201) ++created;
    }
  });
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (created < 2 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(10ms);
  }
  std::this_thread::sleep_for(150ms);  // into the middle of another upload
  kill(server_pid, SIGKILL);
  waitpid(server_pid, nullptr, 0);
  uploads.join();
  close(out_pipe[0]);
  ASSERT_GE(created, 2) << "the uploads did not get going";

  const auto verify = mocarc({"verify", "--db", db_});
  EXPECT_EQ(verify.status, 0) << verify.out << verify.err;
  const json clips = json::parse(mocarc({"ls", "--db", db_, "--json"}).out);
  EXPECT_GE(clips.size(), 3u);  // the first clip, and at least the two answered uploads
  for (const json& c : clips) {
    const auto csv =
        mocarc({"extract", "--db", db_, std::to_string(c["id"].get<int>()), "--format", "csv"});
    ASSERT_EQ(csv.status, 0) << csv.err;
    EXPECT_EQ(std::count(csv.out.begin(), csv.out.end(), '\n'), c["frames"].get<int>() + 1)
        << c["name"];
  }
}

}  // namespace
}  // namespace mocarc::server
