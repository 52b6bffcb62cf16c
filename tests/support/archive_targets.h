// The backends a store test runs on: an in-memory SQLite archive, an SQLite file, and a
// database on the PostgreSQL test cluster that scripts/test.sh starts (scripts/pg_cluster.sh)
// and names in $MOCARC_TEST_POSTGRES_URI. Without that variable (a developer's machine without
// the cluster) the PostgreSQL cases are not instantiated and a note says so; CI always sets it.
#pragma once

#include <string>
#include <vector>

#include "support/test_support.h"

namespace mocarc::test {

enum class ArchiveBackend { kMemory, kFile, kPostgres };

// kMemory and kFile always; kPostgres with the cluster. `with_memory` false leaves kMemory out
// (for tests that need a second connection to the same archive).
std::vector<ArchiveBackend> archive_backends(bool with_memory = true);
std::string backend_name(ArchiveBackend backend);
// The cluster's URI, "" without one.
std::string postgres_test_uri();
// A new, empty archive target: ":memory:", a file in `dir`, or a new database on the cluster.
std::string fresh_archive_target(ArchiveBackend backend, const TempDir& dir,
                                 const std::string& file_name = "archive.db");
// The cluster URI naming another database (a fresh one from fresh_archive_target).
std::string postgres_uri_for(const std::string& database);

// A PostgreSQL cluster of the test's own (scripts/pg_cluster.sh start in a new folder under
// /tmp), for a test that restarts or stops its server: the shared cluster's other users, under
// ctest -j, would lose their connections too. Removed by the destructor (pg_cluster.sh stop).
class OwnPostgresCluster {
 public:
  // Why no cluster can be made on this machine (PostgreSQL 15's binaries absent), "" if one can.
  static std::string unavailable();
  // A test failure, and uri() "", if the cluster does not start.
  OwnPostgresCluster();
  ~OwnPostgresCluster();
  OwnPostgresCluster(const OwnPostgresCluster&) = delete;
  OwnPostgresCluster& operator=(const OwnPostgresCluster&) = delete;

  const std::string& uri() const { return uri_; }
  // pg_cluster.sh restart: a fast stop (clients lose their connections), then a start. Also
  // starts a server that stop_server stopped.
  bool restart();
  // A fast shutdown (SIGINT to the postmaster), waited for; the cluster stays for restart.
  bool stop_server();

 private:
  std::string dir_;
  std::string uri_;
};

}  // namespace mocarc::test
