// Private to the store: one SQL connection, a prepared statement and a transaction guard, with
// an implementation per backend (sqlite_connection.h, postgres_connection.h). The archive's
// logic is written once against these; what differs between the backends' SQL is asked of the
// connection (the dialect members below), so it lives in one place per backend.
//
// Every failure becomes an Error naming the archive and what was being done:
// "archive.db: sqlite: database is locked (while inserting clip cmu/07_01)".
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/bytes.h"
#include "core/error.h"
#include "store/records.h"

namespace mocarc::store {

enum class Backend { kSqlite, kPostgres };

// A statement's backend half. Parameters are 1-based and written ?1, ?2 ... in the SQL of
// either backend; columns are 0-based.
class StatementImpl {
 public:
  virtual ~StatementImpl() = default;
  virtual void bind(int index, std::int64_t value) = 0;
  virtual void bind(int index, double value) = 0;
  virtual void bind(int index, std::string_view text) = 0;
  virtual void bind_blob(int index, ByteView blob) = 0;
  virtual void bind_null(int index) = 0;
  virtual Result<bool> step() = 0;
  virtual void reset() = 0;
  virtual std::int64_t column_int64(int index) const = 0;
  virtual double column_double(int index) const = 0;
  virtual std::string column_text(int index) const = 0;
  // Valid until the next step or reset.
  virtual ByteView column_blob(int index) const = 0;
  virtual bool column_is_null(int index) const = 0;
  // "archive.db: sqlite: " or "postgresql://u@h/db: postgres: ", for messages.
  virtual std::string error_prefix() const = 0;
  virtual const std::string& doing() const = 0;
};

class Statement {
 public:
  explicit Statement(std::unique_ptr<StatementImpl> impl) : impl_(std::move(impl)) {}

  Statement& bind(int index, std::int64_t value) { return impl_->bind(index, value), *this; }
  Statement& bind(int index, double value) { return impl_->bind(index, value), *this; }
  Statement& bind(int index, std::string_view text) { return impl_->bind(index, text), *this; }
  Statement& bind_blob(int index, ByteView blob) { return impl_->bind_blob(index, blob), *this; }
  Statement& bind_null(int index) { return impl_->bind_null(index), *this; }

  // True when a row is available, false when the statement is done.
  Result<bool> step() { return impl_->step(); }
  // Steps a statement that must not return rows (INSERT, UPDATE, DELETE).
  Status run();
  // Steps a query that must return exactly one row and leaves it current.
  Status step_row();
  // Makes the statement ready to run again with new bindings.
  void reset() { impl_->reset(); }

  std::int64_t column_int64(int index) const { return impl_->column_int64(index); }
  double column_double(int index) const { return impl_->column_double(index); }
  std::string column_text(int index) const { return impl_->column_text(index); }
  ByteView column_blob(int index) const { return impl_->column_blob(index); }
  bool column_is_null(int index) const { return impl_->column_is_null(index); }

 private:
  std::unique_ptr<StatementImpl> impl_;
};

// What the storage report asks of the backend: the bytes the archive takes and how they split.
struct BackendUsage {
  std::int64_t total_bytes = 0;  // 0 when unknown (an in-memory archive)
  SqliteUsage detail;
};

class Connection {
 public:
  virtual ~Connection() = default;
  virtual Backend backend() const = 0;
  // The archive as messages name it: a file path, or a URI without its password.
  virtual const std::string& name() const = 0;

  virtual Result<Statement> prepare(std::string_view sql, std::string doing) = 0;
  // Runs SQL that returns no rows (several statements allowed).
  virtual Status exec(std::string_view sql, std::string_view doing) = 0;
  // A write transaction takes the write lock at once (SQLite's BEGIN IMMEDIATE), so that two
  // writers never deadlock on an upgrade; a read transaction is one snapshot.
  virtual Status begin_write(std::string_view doing) = 0;
  virtual Status begin_read(std::string_view doing) = 0;
  // Ends a transaction; rollback ignores failures (the server rolls back on its own).
  virtual Status commit(std::string_view doing) = 0;
  virtual void rollback() noexcept = 0;
  // After a kConnectionLost error: connects again, trying until `wait` has passed (the server
  // may be restarting). A statement outside a transaction tries once by itself; one inside a
  // transaction fails instead, since the server rolled the transaction back. SQLite has no
  // server to lose.
  virtual Status reconnect(std::chrono::milliseconds wait) = 0;

  // Schema (schema.cpp): inside the migrating transaction, keeps other processes from
  // migrating at the same time (SQLite's write lock does it already; PostgreSQL takes an
  // advisory lock); whether a table exists; what marks a new archive as mocarc's.
  virtual Status lock_schema(std::string_view doing) = 0;
  virtual Result<bool> table_exists(std::string_view table) = 0;
  virtual Status mark_new_archive(std::string_view doing) = 0;

  // Dialect. A condition that `column` matches the glob bound at ?`param`, and the value to
  // bind for it (SQLite has GLOB; PostgreSQL gets the glob as an anchored regular expression).
  virtual std::string glob_condition(std::string_view column, int param) const = 0;
  virtual std::string glob_parameter(const std::string& glob) const = 0;
  // An expression over a clip row `c` for the bytes its columns take as stored, less the
  // block_index and body blobs (counted on their own).
  virtual std::string clip_metadata_expression() const = 0;
  // Reads `size` bytes at `offset` of clip `clip_id`'s body without reading the rest.
  virtual Result<Bytes> read_body_span(std::int64_t clip_id, std::int64_t offset, std::int64_t size,
                                       std::string_view doing) = 0;
  // The bytes the archive takes, within the transaction the caller holds.
  virtual Result<BackendUsage> usage() = 0;
  // Integrity checks the database itself offers, as problems ("database", ...).
  virtual Status check_integrity(std::vector<VerifyProblem>& problems) = 0;
};

// A write transaction, rolled back on destruction unless committed; or a read transaction
// (one snapshot), ended on destruction.
class Transaction {
 public:
  static Result<Transaction> begin(Connection& connection, std::string doing);
  static Result<Transaction> begin_read(Connection& connection, std::string doing);
  Transaction(Transaction&& other) noexcept;
  Transaction& operator=(Transaction&&) = delete;
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  ~Transaction();

  Status commit();

 private:
  Transaction(Connection& connection, std::string doing)
      : connection_(&connection), doing_(std::move(doing)) {}
  Connection* connection_;
  std::string doing_;
  bool open_ = true;
};

// The uint64 bit pattern of a checksum as a signed 64-bit column, and back.
inline std::int64_t to_sql_bits(std::uint64_t v) { return static_cast<std::int64_t>(v); }
inline std::uint64_t from_sql_bits(std::int64_t v) { return static_cast<std::uint64_t>(v); }

// Runs `sql` and calls `on_row` for each row. A scan that stops on a damaged database is a
// problem to report (where "database"), not an error; any other failure is an error.
Status scan_rows(Connection& c, std::string_view sql, std::string_view doing,
                 std::vector<VerifyProblem>& problems,
                 const std::function<void(Statement&)>& on_row);

// One value of a query that returns one row.
Result<std::int64_t> query_int(Connection& c, std::string_view sql, std::string doing);

}  // namespace mocarc::store
