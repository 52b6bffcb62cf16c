#include "support/archive_targets.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <thread>

#include "store/libpq_library.h"

namespace mocarc::test {

std::string postgres_test_uri() {
  const char* uri = std::getenv("MOCARC_TEST_POSTGRES_URI");
  return uri ? uri : "";
}

std::vector<ArchiveBackend> archive_backends(bool with_memory) {
  std::vector<ArchiveBackend> out;
  if (with_memory) out.push_back(ArchiveBackend::kMemory);
  out.push_back(ArchiveBackend::kFile);
  if (!postgres_test_uri().empty()) {
    out.push_back(ArchiveBackend::kPostgres);
  } else {
    static bool noted = false;
    if (!noted) {
      std::cerr << "note: MOCARC_TEST_POSTGRES_URI is not set, so the PostgreSQL cases are left "
                   "out; scripts/test.sh starts a cluster and sets it\n";
      noted = true;
    }
  }
  return out;
}

std::string backend_name(ArchiveBackend backend) {
  switch (backend) {
    case ArchiveBackend::kMemory:
      return "Memory";
    case ArchiveBackend::kFile:
      return "File";
    case ArchiveBackend::kPostgres:
      return "Postgres";
  }
  return "?";
}

std::string postgres_uri_for(const std::string& database) {
  // The cluster's URI names database "postgres": postgresql://user:pw@/postgres?host=DIR.
  std::string uri = postgres_test_uri();
  const std::size_t at = uri.find("/postgres");
  if (at == std::string::npos) return uri;
  return uri.substr(0, at + 1) + database + uri.substr(at + 9);
}

std::string fresh_archive_target(ArchiveBackend backend, const TempDir& dir,
                                 const std::string& file_name) {
  if (backend == ArchiveBackend::kMemory) return ":memory:";
  if (backend == ArchiveBackend::kFile) return (dir / file_name).string();
  static std::atomic<int> counter{0};
  const std::string database =
      "mocarc_test_" + std::to_string(getpid()) + "_" + std::to_string(counter++);
  // Through the library as the backend loads it (store/libpq_library.h), not a linked one.
  auto loaded = store::load_libpq();
  EXPECT_TRUE(loaded.ok()) << loaded.error().message;
  if (!loaded) return postgres_uri_for(database);
  const store::LibPq& pq = **loaded;
  const std::string admin_uri = postgres_test_uri();
  const char* keywords[] = {"dbname", nullptr};
  const char* values[] = {admin_uri.c_str(), nullptr};
  PGconn* admin = pq.PQconnectdbParams(keywords, values, /*expand_dbname=*/1);
  EXPECT_EQ(pq.PQstatus(admin), CONNECTION_OK) << pq.PQerrorMessage(admin);
  PGresult* r = pq.PQexec(admin, ("CREATE DATABASE " + database).c_str());
  EXPECT_EQ(pq.PQresultStatus(r), PGRES_COMMAND_OK) << pq.PQresultErrorMessage(r);
  pq.PQclear(r);
  pq.PQfinish(admin);
  return postgres_uri_for(database);
}

namespace {

std::string pg_bindir() {
  const char* dir = std::getenv("PG_BINDIR");  // as pg_cluster.sh takes it
  return dir && *dir ? dir : "/usr/lib/postgresql/15/bin";
}

// pg_cluster.sh COMMAND DIR, its stdout; its stderr goes to the test's (shown on failure).
bool pg_cluster(const std::string& command, const std::string& dir, std::string* out = nullptr) {
  const std::string line =
      "'" + (scripts_dir() / "pg_cluster.sh").string() + "' " + command + " '" + dir + "'";
  FILE* pipe = popen(line.c_str(), "r");
  if (pipe == nullptr) return false;
  char buffer[512];
  std::string text;
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) text += buffer;
  const int status = pclose(pipe);
  while (!text.empty() && text.back() == '\n') text.pop_back();
  if (out) *out = text;
  return status == 0;
}

}  // namespace

std::string OwnPostgresCluster::unavailable() {
  const std::string initdb = pg_bindir() + "/initdb";
  if (access(initdb.c_str(), X_OK) != 0) {
    return initdb +
           " not found: this test makes a PostgreSQL 15 cluster of its own "
           "(scripts/pg_cluster.sh; scripts/setup.sh installs postgresql-15)";
  }
  return "";
}

OwnPostgresCluster::OwnPostgresCluster() {
  // Under /tmp, as scripts/test.sh does: the socket path must be short.
  char dir[] = "/tmp/mocarc-pg.XXXXXX";
  if (mkdtemp(dir) == nullptr) {
    ADD_FAILURE() << "cannot make a folder for the cluster: " << std::strerror(errno);
    return;
  }
  dir_ = dir;
  std::string uri;
  if (!pg_cluster("start", dir_, &uri) || uri.empty()) {
    ADD_FAILURE() << "pg_cluster.sh start " << dir_ << " failed (its message above)";
    return;
  }
  uri_ = uri;
}

OwnPostgresCluster::~OwnPostgresCluster() {
  if (!dir_.empty() && !pg_cluster("stop", dir_))
    std::cerr << "pg_cluster.sh stop " << dir_ << " failed\n";
}

bool OwnPostgresCluster::restart() { return !dir_.empty() && pg_cluster("restart", dir_); }

bool OwnPostgresCluster::stop_server() {
  std::ifstream pid_file(dir_ + "/data/postmaster.pid");
  pid_t pid = 0;
  if (!(pid_file >> pid) || pid <= 0 || kill(pid, SIGINT) != 0) return false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (kill(pid, 0) == 0) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return true;
}

}  // namespace mocarc::test
