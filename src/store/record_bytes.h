// The SQL function mocarc_record_bytes(v1, ..., vn): the bytes SQLite's record format takes for
// a row of those values (file format 4: a header of varints, its own length and one serial type
// per column, then the values), which is what dbstat counts as payload. The SQLite backend
// measures each clip row's metadata with it (SqliteConnection::clip_metadata_expression), so
// that the metadata a clip stores is measured, not estimated.
#pragma once

#include "core/error.h"

struct sqlite3;

namespace mocarc::store {

// Registers mocarc_record_bytes on a connection. A REAL value with no fractional part (below
// 2^47 in magnitude) is counted as SQLite stores it in a REAL column: as an integer.
Status register_record_bytes(sqlite3* db);

}  // namespace mocarc::store
