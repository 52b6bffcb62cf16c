// The schema as numbered migrations (schema/NNN_name.sql, embedded at build time). Migration N
// brings the database from user_version N-1 to N.
#pragma once

#include <string_view>
#include <vector>

namespace mocarc::store {

struct Migration {
  int version;
  std::string_view file;
  std::string_view sql;
};

const std::vector<Migration>& migrations();

}  // namespace mocarc::store
