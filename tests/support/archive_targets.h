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

}  // namespace mocarc::test
