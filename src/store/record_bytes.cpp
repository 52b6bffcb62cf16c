#include "store/record_bytes.h"

#include <sqlite3.h>

#include <cmath>

namespace mocarc::store {

namespace {

int varint_bytes(std::uint64_t v) {
  int n = 1;
  for (; v >= 0x80 && n < 9; v >>= 7) ++n;
  return n;
}

// Bytes of an integer value in a record (a REAL column stores integral values this way too).
int integer_bytes(std::int64_t v) {
  const std::uint64_t magnitude =
      v < 0 ? ~static_cast<std::uint64_t>(v) : static_cast<std::uint64_t>(v);
  if (magnitude < (1u << 7)) return 1;
  if (magnitude < (1u << 15)) return 2;
  if (magnitude < (1u << 23)) return 3;
  if (magnitude < (1ull << 31)) return 4;
  if (magnitude < (1ull << 47)) return 6;
  return 8;
}

// Serial type and value bytes of one value (https://www.sqlite.org/fileformat.html, 2.1).
struct Column {
  std::uint64_t serial_type;
  std::int64_t bytes;
};

Column integer_column(std::int64_t v) {
  if (v == 0 || v == 1) return {static_cast<std::uint64_t>(8 + v), 0};
  const int bytes = integer_bytes(v);
  const std::uint64_t type = bytes <= 4 ? static_cast<std::uint64_t>(bytes) : bytes == 6 ? 5 : 6;
  return {type, bytes};
}

Column column_of(sqlite3_value* v) {
  switch (sqlite3_value_type(v)) {
    case SQLITE_INTEGER:
      return integer_column(sqlite3_value_int64(v));
    case SQLITE_FLOAT: {
      const double x = sqlite3_value_double(v);
      constexpr double kIntegralLimit = 140737488355328.0;  // 2^47
      if (std::isfinite(x) && x == std::floor(x) && std::abs(x) < kIntegralLimit)
        return integer_column(static_cast<std::int64_t>(x));
      return {7, 8};
    }
    case SQLITE_TEXT: {
      const auto n = static_cast<std::uint64_t>(sqlite3_value_bytes(v));
      return {13 + 2 * n, static_cast<std::int64_t>(n)};
    }
    case SQLITE_BLOB: {
      const auto n = static_cast<std::uint64_t>(sqlite3_value_bytes(v));
      return {12 + 2 * n, static_cast<std::int64_t>(n)};
    }
    default:
      return {0, 0};  // NULL, and an INTEGER PRIMARY KEY column (the rowid is not in the record)
  }
}

void record_bytes(sqlite3_context* context, int argc, sqlite3_value** argv) {
  std::int64_t types = 0, body = 0;
  for (int i = 0; i < argc; ++i) {
    const Column c = column_of(argv[i]);
    types += varint_bytes(c.serial_type);
    body += c.bytes;
  }
  // The header's length varint counts itself.
  std::int64_t header = types + 1;
  while (varint_bytes(static_cast<std::uint64_t>(header)) + types != header)
    header = types + varint_bytes(static_cast<std::uint64_t>(header));
  sqlite3_result_int64(context, header + body);
}

}  // namespace

Status register_record_bytes(sqlite3* db) {
  const int rc =
      sqlite3_create_function_v2(db, "mocarc_record_bytes", -1, SQLITE_UTF8 | SQLITE_DETERMINISTIC,
                                 nullptr, record_bytes, nullptr, nullptr, nullptr);
  if (rc != SQLITE_OK) {
    return make_error(ErrorCode::kIo, std::string("sqlite: registering mocarc_record_bytes: ") +
                                          sqlite3_errstr(rc));
  }
  return Status::success();
}

}  // namespace mocarc::store
