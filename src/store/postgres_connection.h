// The PostgreSQL backend: one libpq connection to a database named by a connection URI
// ("postgresql://user:password@host:port/db", "postgres://..."; libpq's own parameters in the
// query string, such as ?host=/run/postgresql for a Unix socket). Messages and the archive's
// name never show the password. libpq-fe.h stays in the .cpp file.
#pragma once

#include <memory>
#include <string>

#include "core/error.h"
#include "store/sql.h"

namespace mocarc::store {

// Whether `target` names a PostgreSQL database rather than a file.
bool is_postgres_uri(const std::string& target);
// The URI without its password ("postgresql://user@host/db").
std::string redact_uri(const std::string& uri);

Result<std::unique_ptr<Connection>> open_postgres(const std::string& uri);

}  // namespace mocarc::store
