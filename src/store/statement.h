// Private to the store: an RAII prepared statement and a transaction guard over one sqlite3
// connection. Every SQLite failure becomes an Error naming the file and what was being done:
// "archive.db: sqlite: database is locked (while inserting clip cmu/07_01)".
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <string>
#include <string_view>

#include "core/bytes.h"
#include "core/error.h"

namespace mocarc::store {

// The connection and the file name used in messages (a view of the Archive's own string).
struct Connection {
  sqlite3* db = nullptr;
  std::string_view path;
};

// kIo for most failures; kCorrupt when SQLite says the file itself is damaged or not a database.
Error sqlite_error(const Connection& connection, int rc, std::string_view doing);

// Runs SQL that returns no rows (several statements allowed).
Status exec(const Connection& connection, std::string_view sql, std::string_view doing);

class Statement {
 public:
  static Result<Statement> prepare(const Connection& connection, std::string_view sql,
                                   std::string doing);
  Statement(Statement&& other) noexcept;
  Statement& operator=(Statement&& other) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement();

  // Parameters are 1-based (?1, ?2 ...). A failed bind is reported by the next step().
  Statement& bind(int index, std::int64_t value);
  Statement& bind(int index, double value);
  Statement& bind(int index, std::string_view text);
  Statement& bind_blob(int index, ByteView blob);
  Statement& bind_null(int index);

  // True when a row is available, false when the statement is done.
  Result<bool> step();
  // Steps a statement that must not return rows (INSERT, UPDATE, DELETE).
  Status run();
  // Steps a query that must return exactly one row and leaves it current.
  Status step_row();
  // Makes the statement ready to run again with new bindings.
  void reset();

  // Columns are 0-based.
  std::int64_t column_int64(int index) const;
  double column_double(int index) const;
  std::string column_text(int index) const;
  // Valid until the next step or reset.
  ByteView column_blob(int index) const;
  bool column_is_null(int index) const;

 private:
  Statement(Connection connection, sqlite3_stmt* stmt, std::string doing);
  Statement& check_bind(int rc);

  Connection connection_;
  sqlite3_stmt* stmt_;
  std::string doing_;
  int bind_rc_ = SQLITE_OK;
};

// BEGIN IMMEDIATE on creation; ROLLBACK in the destructor unless commit() succeeded. The
// destructor never throws and never reports: a failed rollback leaves SQLite to roll back the
// journal on the next open, which is still all-or-nothing.
class Transaction {
 public:
  static Result<Transaction> begin(const Connection& connection, std::string doing);
  Transaction(Transaction&& other) noexcept;
  Transaction& operator=(Transaction&&) = delete;
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  ~Transaction();

  Status commit();

 private:
  Transaction(Connection connection, std::string doing)
      : connection_(connection), doing_(std::move(doing)) {}
  Connection connection_;
  std::string doing_;
  bool open_ = true;
};

// The uint64 bit pattern of a checksum as SQLite's signed INTEGER, and back.
inline std::int64_t to_sql_bits(std::uint64_t v) { return static_cast<std::int64_t>(v); }
inline std::uint64_t from_sql_bits(std::int64_t v) { return static_cast<std::uint64_t>(v); }

}  // namespace mocarc::store
