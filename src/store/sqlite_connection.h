// The SQLite backend: one archive file (or ":memory:"), WAL, foreign keys, its own
// application_id. sqlite3.h stays in the .cpp files.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "core/error.h"
#include "store/sql.h"

namespace mocarc::store {

// "MCA2": the layout of schema/sqlite/. "MCAR" was the unreleased layout before it, refused.
inline constexpr std::int32_t kApplicationId = 0x4d434132;
inline constexpr std::int32_t kUnreleasedApplicationId = 0x4d434152;
// Page size of archives created by this build, chosen by measurement (docs/format.md).
inline constexpr int kNewArchivePageSize = 1024;

// Opens (creating unless `must_exist`) and checks that the file is an archive of this layout
// or empty; the schema is migrated by the caller (schema.h).
Result<std::unique_ptr<Connection>> open_sqlite(const std::string& path, bool must_exist);

}  // namespace mocarc::store
