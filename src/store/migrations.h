// The schema as numbered migrations per backend (schema/sqlite/NNN_name.sql and
// schema/postgres/NNN_name.sql, embedded at build time), each applied once and recorded in the
// archive's schema_migrations table (schema.cpp).
#pragma once

#include <string_view>
#include <vector>

#include "store/sql.h"

namespace mocarc::store {

struct Migration {
  int version;
  std::string_view file;
  std::string_view sql;
};

const std::vector<Migration>& migrations(Backend backend);

}  // namespace mocarc::store
