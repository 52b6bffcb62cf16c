#include "support/archive_targets.h"

#include <libpq-fe.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <iostream>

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
  PGconn* admin = PQconnectdb(postgres_test_uri().c_str());
  EXPECT_EQ(PQstatus(admin), CONNECTION_OK) << PQerrorMessage(admin);
  PGresult* r = PQexec(admin, ("CREATE DATABASE " + database).c_str());
  EXPECT_EQ(PQresultStatus(r), PGRES_COMMAND_OK) << PQresultErrorMessage(r);
  PQclear(r);
  PQfinish(admin);
  return postgres_uri_for(database);
}

}  // namespace mocarc::test
