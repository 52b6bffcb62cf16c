// An archive shared by several processes and machines: --db as a PostgreSQL URI, concurrent
// ingest workers, a worker killed mid-clip, and `mocarc copy` between backends. Runs on an SQLite
// file and on the PostgreSQL test cluster (support/archive_targets.h). The PostgreSQL server
// restarted, or gone, during an ingest: on a cluster of the test's own.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "cli_run.h"
#include "store/archive.h"
#include "store/libpq_library.h"
#include "support/archive_targets.h"
#include "support/test_support.h"

namespace mocarc::cli {
namespace {

namespace fs = std::filesystem;
using test::ArchiveBackend;

// Starts the mocarc binary with `args`, its stdout in `out_file`, its stderr in `err_file`.
pid_t spawn(const std::vector<std::string>& args, const std::string& out_file,
            const std::string& err_file = "/dev/null") {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  const int out = open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const int err = open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  dup2(out, 1);
  dup2(err, 2);
  std::vector<const char*> argv{"mocarc"};
  for (const std::string& a : args) argv.push_back(a.c_str());
  argv.push_back(nullptr);
  execv(test::mocarc_binary().c_str(), const_cast<char* const*>(argv.data()));
  _exit(127);
}

int wait_for(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// `copies` clips in a folder: each data file under several names.
fs::path source_folder(const test::TempDir& dir, int copies) {
  const fs::path src = dir / "src";
  fs::create_directories(src);
  for (int i = 0; i < copies; ++i) {
    fs::copy_file(test::data_file(i % 2 ? "dataset-1_walk_normal_002.bvh" : "02_01.bvh"),
                  src / ("take_" + std::to_string(i) + ".bvh"));
  }
  return src;
}

class SharedArchive : public ::testing::TestWithParam<ArchiveBackend> {
 protected:
  void SetUp() override { db_ = test::fresh_archive_target(GetParam(), dir_); }
  test::TempDir dir_;
  std::string db_;
};

INSTANTIATE_TEST_SUITE_P(Backends, SharedArchive,
                         ::testing::ValuesIn(test::archive_backends(/*with_memory=*/false)),
                         [](const auto& info) { return test::backend_name(info.param); });

// Three ingest processes over the same folder split it: each clip is encoded by one of them.
TEST_P(SharedArchive, ThreeConcurrentIngestsArchiveEachClipExactlyOnce) {
  const fs::path src = source_folder(dir_, 18);
  std::vector<pid_t> workers;
  for (int w = 0; w < 3; ++w) {
    workers.push_back(spawn({"ingest", "--db", db_, "--jobs", "1", "--json", src.string()},
                            (dir_ / ("worker" + std::to_string(w) + ".json")).string()));
  }
  int archived = 0, elsewhere = 0;
  for (int w = 0; w < 3; ++w) {
    EXPECT_EQ(wait_for(workers[w]), 0) << "worker " << w;
    const auto summary = nlohmann::json::parse(
        test::read_text(dir_ / ("worker" + std::to_string(w) + ".json")), nullptr, false);
    ASSERT_FALSE(summary.is_discarded()) << "worker " << w;
    archived += summary["archived"].get<int>();
    elsewhere += summary["claimed_elsewhere"].get<int>() + summary["unchanged"].get<int>();
  }
  // Encoded once in all: what one worker archived the others found claimed or archived.
  EXPECT_EQ(archived, 18);
  EXPECT_EQ(elsewhere, 2 * 18);
  const auto clips = nlohmann::json::parse(mocarc({"ls", "--db", db_, "--json"}).out);
  EXPECT_EQ(clips.size(), 18u);
  const CliRun verify = mocarc({"verify", "--db", db_});
  EXPECT_EQ(verify.status, 0) << verify.out << verify.err;
}

// A worker killed mid-ingest leaves whole clips only; its claim expires and another worker
// finishes the folder.
TEST_P(SharedArchive, AWorkerKilledMidClipLeavesWholeClipsAndItsClaimExpires) {
  const fs::path src = source_folder(dir_, 60);
  ASSERT_EQ(mocarc({"ls", "--db", db_}).status, GetParam() == ArchiveBackend::kFile ? 3 : 0);
  const pid_t pid =
      spawn({"ingest", "--db", db_, "--jobs", "1", "--claim-lease", "1", src.string()},
            (dir_ / "killed.txt").string());
  usleep(700 * 1000);
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status))
      << "the ingest finished before the kill; the test needs more files";
  const CliRun verify = mocarc({"verify", "--db", db_});
  EXPECT_EQ(verify.status, 0) << verify.out << verify.err;
  // Claims are held to the second: a lease of 1 s has surely passed 2.2 s on.
  usleep(2200 * 1000);
  const CliRun finish = mocarc({"ingest", "--db", db_, "--json", src.string()});
  EXPECT_EQ(finish.status, 0) << finish.err;
  const auto summary = nlohmann::json::parse(finish.out);
  EXPECT_EQ(summary["claimed_elsewhere"].get<int>(), 0);
  const auto clips = nlohmann::json::parse(mocarc({"ls", "--db", db_, "--json"}).out);
  EXPECT_EQ(clips.size(), 60u);
  EXPECT_EQ(mocarc({"verify", "--db", db_}).status, 0);
}

// copy goes between backends without re-encoding: every clip extracts byte for byte the same.
TEST_P(SharedArchive, CopyThereAndBackExtractsEveryClipByteForByte) {
  const std::string first = (dir_ / "first.db").string(), back = (dir_ / "back.db").string();
  ASSERT_EQ(mocarc({"ingest", "--db", first, "--collection", "c",
                    test::data_dir().string() + "/02_01.bvh"})
                .status,
            0);
  ASSERT_EQ(mocarc({"ingest", "--db", first, "--collection", "d",
                    test::data_dir().string() + "/dataset-1_walk_normal_002.bvh"})
                .status,
            0);
  const CliRun there = mocarc({"copy", first, db_});
  ASSERT_EQ(there.status, 0) << there.err;
  EXPECT_NE(there.out.find("copy: 2 clips"), std::string::npos) << there.out;
  const CliRun again = mocarc({"copy", first, db_});
  EXPECT_NE(again.out.find("2 already there"), std::string::npos) << again.out;
  ASSERT_EQ(mocarc({"copy", db_, back}).status, 0);
  for (const std::string& archive : {first, db_, back}) {
    EXPECT_EQ(mocarc({"verify", "--db", archive}).status, 0) << archive;
  }
  for (const std::string clip : {"02_01", "dataset-1_walk_normal_002"}) {
    const CliRun a = mocarc({"extract", "--db", first, clip});
    const CliRun b = mocarc({"extract", "--db", back, clip});
    const CliRun c = mocarc({"extract", "--db", db_, clip, "--format", "csv"});
    const CliRun d = mocarc({"extract", "--db", first, clip, "--format", "csv"});
    ASSERT_EQ(a.status, 0) << a.err;
    EXPECT_FALSE(a.out.empty());
    EXPECT_EQ(a.out, b.out) << clip;
    EXPECT_EQ(c.out, d.out) << clip;
  }
  // The records came over: same frames, errors and source.
  const auto left = nlohmann::json::parse(mocarc({"ls", "--db", first, "--json"}).out);
  const auto right = nlohmann::json::parse(mocarc({"ls", "--db", back, "--json"}).out);
  ASSERT_EQ(left.size(), right.size());
  for (std::size_t i = 0; i < left.size(); ++i) {
    for (const char* key : {"name", "collection", "frames", "max_err", "d", "source_path"}) {
      EXPECT_EQ(left[i][key], right[i][key]) << key;
    }
  }
}

// A URI's mistakes are clear errors (exit status 1), and its password is never printed.
TEST(PostgresUri, AWrongPasswordOrHostIsAClearErrorWithoutThePassword) {
  if (test::postgres_test_uri().empty()) {
    GTEST_SKIP() << "needs the PostgreSQL test cluster (MOCARC_TEST_POSTGRES_URI, set by "
                    "scripts/test.sh)";
  }
  std::string uri = test::postgres_test_uri();
  const std::size_t colon = uri.find(':', uri.find("://") + 3);
  const std::size_t at = uri.find('@');
  ASSERT_NE(colon, std::string::npos);
  const std::string wrong = uri.substr(0, colon + 1) + "not-the-password-42" + uri.substr(at);
  const CliRun bad_password = mocarc({"ls", "--db", wrong});
  EXPECT_EQ(bad_password.status, 1) << bad_password.err;
  EXPECT_NE(bad_password.err.find("password authentication failed"), std::string::npos)
      << bad_password.err;
  EXPECT_EQ(bad_password.err.find("not-the-password-42"), std::string::npos) << bad_password.err;

  const std::string no_host = uri.substr(0, uri.find('?')) + "?host=/nonexistent-mocarc-socket-dir";
  const CliRun bad_host = mocarc({"report", "--db", no_host});
  EXPECT_EQ(bad_host.status, 1) << bad_host.err;
  EXPECT_NE(bad_host.err.find("cannot connect"), std::string::npos) << bad_host.err;
  EXPECT_EQ(bad_host.err.find(uri.substr(colon + 1, at - colon - 1)), std::string::npos)
      << bad_host.err;
}

// ---- The server restarted, or gone, during an ingest

// An ingest run as a child process, killed by the destructor if a failed assertion leaves it
// running.
class Child {
 public:
  explicit Child(pid_t pid) : pid_(pid) {}
  ~Child() {
    if (pid_ <= 0) return;
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
  }
  bool running() {
    if (pid_ <= 0) return false;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == 0) return true;
    pid_ = -1;
    status_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return false;
  }
  // The exit status; -1 if it did not end within `timeout` (then it is killed): a hang fails.
  int wait(std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (running()) {
      if (std::chrono::steady_clock::now() > deadline) {
        kill(pid_, SIGKILL);
        waitpid(pid_, nullptr, 0);
        pid_ = -1;
        return -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return status_;
  }

 private:
  pid_t pid_;
  int status_ = -1;
};

// The rows of `table` in the archive at `uri`; -1 while the server or the table is not there.
int rows_in(const std::string& uri, const std::string& table) {
  auto loaded = store::load_libpq();
  if (!loaded) return -1;
  const store::LibPq& pq = **loaded;
  const char* keywords[] = {"dbname", nullptr};
  const char* values[] = {uri.c_str(), nullptr};
  PGconn* c = pq.PQconnectdbParams(keywords, values, /*expand_dbname=*/1);
  int rows = -1;
  if (pq.PQstatus(c) == CONNECTION_OK) {
    PGresult* r = pq.PQexec(c, ("SELECT COUNT(*) FROM " + table).c_str());
    if (pq.PQresultStatus(r) == PGRES_TUPLES_OK) rows = std::atoi(pq.PQgetvalue(r, 0, 0));
    pq.PQclear(r);
  }
  pq.PQfinish(c);
  return rows;
}

// Whether the first clip came in while the ingest runs (polled for up to 5 minutes: a loaded
// machine encodes slowly).
bool first_clip_in(Child& ingest, const std::string& uri) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
  while (std::chrono::steady_clock::now() < deadline && ingest.running()) {
    if (rows_in(uri, "clips") >= 1) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return false;
}

// The first CMU clips of the corpus by name (each takes a second or more to encode here, so the
// server is restarted with most of them still to come).
std::vector<std::string> cmu_clips(std::size_t count) {
  std::vector<std::string> paths;
  for (const auto& entry : fs::directory_iterator(test::corpus_dir() / "cmu")) {
    if (entry.path().extension() == ".bvh") paths.push_back(entry.path().string());
  }
  std::sort(paths.begin(), paths.end());
  if (paths.size() > count) paths.resize(count);
  return paths;
}

class SharedArchiveRestart : public ::testing::Test {
 protected:
  static constexpr std::size_t kClips = 8;
  void SetUp() override {
    if (const std::string why = test::OwnPostgresCluster::unavailable(); !why.empty())
      GTEST_SKIP() << why;
    MOCARC_SKIP_WITHOUT_CORPUS();
    clips_ = cmu_clips(kClips);
    if (clips_.size() < kClips)
      GTEST_SKIP() << "needs " << kClips << " .bvh files in " << test::corpus_dir() / "cmu";
    cluster_ = std::make_unique<test::OwnPostgresCluster>();
    ASSERT_FALSE(cluster_->uri().empty());
    uri_ = cluster_->uri();
  }
  // mocarc ingest --jobs 1 --json of the clips into the cluster, its output in dir_.
  pid_t start_ingest() {
    std::vector<std::string> args{"ingest", "--db", uri_, "--jobs", "1", "--json"};
    args.insert(args.end(), clips_.begin(), clips_.end());
    return spawn(args, (dir_ / "out.json").string(), (dir_ / "err.txt").string());
  }
  nlohmann::json summary() const {
    return nlohmann::json::parse(test::read_text(dir_ / "out.json"), nullptr, false);
  }
  std::string err() const { return test::read_text(dir_ / "err.txt"); }

  test::TempDir dir_;
  std::vector<std::string> clips_;
  std::unique_ptr<test::OwnPostgresCluster> cluster_;
  std::string uri_;
};

// A server restarted mid-ingest: the clip in flight fails with a message saying the connection
// was lost, is retried once the server is back, and every clip ends up archived once, whole.
TEST_F(SharedArchiveRestart, TheClipInFlightIsRetriedAfterAServerRestartAndEveryClipArchivedOnce) {
  Child ingest(start_ingest());
  ASSERT_TRUE(first_clip_in(ingest, uri_)) << "no clip came in while the ingest ran: " << err();
  ASSERT_TRUE(ingest.running())
      << "the ingest finished before the restart; the test needs more or longer clips";
  ASSERT_TRUE(cluster_->restart());
  // Generous: the ingest waits up to 30 s for the server, and a loaded machine encodes slowly.
  const int status = ingest.wait(std::chrono::minutes(10));
  const std::string messages = err();
  EXPECT_EQ(status, 0) << messages;
  EXPECT_NE(messages.find("the connection to the server was lost"), std::string::npos) << messages;
  EXPECT_NE(messages.find("reconnected, retrying"), std::string::npos) << messages;
  const auto s = summary();
  ASSERT_FALSE(s.is_discarded()) << messages;
  EXPECT_EQ(s["archived"].get<int>(), static_cast<int>(kClips)) << s.dump(1);
  EXPECT_EQ(s["failed"].get<int>(), 0) << s.dump(1);

  const CliRun ls = mocarc({"ls", "--db", uri_, "--json"});
  ASSERT_EQ(ls.status, 0) << ls.err;
  std::multiset<std::string> names;
  for (const auto& clip : nlohmann::json::parse(ls.out)) names.insert(clip["name"]);
  for (const std::string& path : clips_) {
    EXPECT_EQ(names.count(fs::path(path).stem().string()), 1u) << path;
  }
  EXPECT_EQ(names.size(), kClips);
  // Each insert dropped its claim in its transaction, the retried one's too.
  EXPECT_EQ(rows_in(uri_, "ingest_claims"), 0);
  const CliRun verify = mocarc({"verify", "--db", uri_});
  EXPECT_EQ(verify.status, 0) << verify.out << verify.err;
}

// A server that does not come back: the ingest gives up on the clip in flight after its wait
// (30 s) with a message saying so, fails the rest at once, exits 1, and leaves whole clips only.
TEST_F(SharedArchiveRestart, AServerThatDoesNotComeBackFailsTheIngestWithoutHangingOrHalfClips) {
  Child ingest(start_ingest());
  ASSERT_TRUE(first_clip_in(ingest, uri_)) << "no clip came in while the ingest ran: " << err();
  ASSERT_TRUE(ingest.running())
      << "the ingest finished before the server stopped; the test needs more or longer clips";
  ASSERT_TRUE(cluster_->stop_server());
  const int status = ingest.wait(std::chrono::minutes(10));
  const std::string messages = err();
  EXPECT_EQ(status, 1) << messages;
  EXPECT_NE(messages.find("the server did not come back within 30 s"), std::string::npos)
      << messages;
  const auto s = summary();
  ASSERT_FALSE(s.is_discarded()) << messages;
  const int archived = s["archived"].get<int>();
  EXPECT_GE(archived, 1);
  EXPECT_GE(s["failed"].get<int>(), 1);
  EXPECT_EQ(archived + s["failed"].get<int>(), static_cast<int>(kClips)) << s.dump(1);

  ASSERT_TRUE(cluster_->restart());
  const auto clips = nlohmann::json::parse(mocarc({"ls", "--db", uri_, "--json"}).out);
  EXPECT_EQ(clips.size(), static_cast<std::size_t>(archived));
  const CliRun verify = mocarc({"verify", "--db", uri_});
  EXPECT_EQ(verify.status, 0) << verify.out << verify.err;
}

}  // namespace
}  // namespace mocarc::cli
