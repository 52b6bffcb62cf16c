// The schema: each backend's numbered migrations (migrations.h), applied once each, in order,
// all pending ones in one transaction, and recorded in schema_migrations. An archive that records
// a migration this build does not know is newer than this build and is refused, and so is one of
// another archive format (table archive_format), or of none: an unreleased build's.
#pragma once

#include "core/error.h"
#include "store/sql.h"

namespace mocarc::store {

// The archive format this build writes and reads (docs/format.md, "Format policy").
inline constexpr int kArchiveFormat = 1;

// Brings the archive to the newest schema of its backend; returns the newest version applied.
Result<int> migrate(Connection& c);

}  // namespace mocarc::store
