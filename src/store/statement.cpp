#include "store/statement.h"

#include <utility>

namespace mocarc::store {

Error sqlite_error(const Connection& connection, int rc, std::string_view doing) {
  const int primary = rc & 0xff;
  // A damaged file is corrupt data (exit status 4), not an I/O refusal.
  const ErrorCode code = (primary == SQLITE_CORRUPT || primary == SQLITE_NOTADB)
                             ? ErrorCode::kCorrupt
                             : ErrorCode::kIo;
  // sqlite3_errmsg describes the connection's latest failure, which is this one except for
  // bind misuse; sqlite3_errstr always matches the code.
  const bool latest = connection.db != nullptr && (sqlite3_extended_errcode(connection.db) == rc ||
                                                   sqlite3_errcode(connection.db) == rc);
  const char* message = latest ? sqlite3_errmsg(connection.db) : sqlite3_errstr(rc);
  return make_error(code, std::string(connection.path) + ": sqlite: " + message + " (while " +
                              std::string(doing) + ")");
}

Status exec(const Connection& connection, std::string_view sql, std::string_view doing) {
  const std::string text(sql);
  const int rc = sqlite3_exec(connection.db, text.c_str(), nullptr, nullptr, nullptr);
  if (rc != SQLITE_OK) return sqlite_error(connection, rc, doing);
  return Status::success();
}

Statement::Statement(Connection connection, sqlite3_stmt* stmt, std::string doing)
    : connection_(connection), stmt_(stmt), doing_(std::move(doing)) {}

Result<Statement> Statement::prepare(const Connection& connection, std::string_view sql,
                                     std::string doing) {
  sqlite3_stmt* stmt = nullptr;
  const int rc =
      sqlite3_prepare_v2(connection.db, sql.data(), static_cast<int>(sql.size()), &stmt, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_finalize(stmt);
    return sqlite_error(connection, rc, doing);
  }
  return Statement(connection, stmt, std::move(doing));
}

Statement::Statement(Statement&& other) noexcept
    : connection_(other.connection_),
      stmt_(std::exchange(other.stmt_, nullptr)),
      doing_(std::move(other.doing_)),
      bind_rc_(other.bind_rc_) {}

Statement& Statement::operator=(Statement&& other) noexcept {
  if (this != &other) {
    sqlite3_finalize(stmt_);
    connection_ = other.connection_;
    stmt_ = std::exchange(other.stmt_, nullptr);
    doing_ = std::move(other.doing_);
    bind_rc_ = other.bind_rc_;
  }
  return *this;
}

Statement::~Statement() { sqlite3_finalize(stmt_); }

Statement& Statement::check_bind(int rc) {
  if (rc != SQLITE_OK && bind_rc_ == SQLITE_OK) bind_rc_ = rc;
  return *this;
}

Statement& Statement::bind(int index, std::int64_t value) {
  return check_bind(sqlite3_bind_int64(stmt_, index, value));
}

Statement& Statement::bind(int index, double value) {
  return check_bind(sqlite3_bind_double(stmt_, index, value));
}

Statement& Statement::bind(int index, std::string_view text) {
  return check_bind(
      sqlite3_bind_text64(stmt_, index, text.data(), text.size(), SQLITE_TRANSIENT, SQLITE_UTF8));
}

Statement& Statement::bind_blob(int index, ByteView blob) {
  // A zero-length blob is bound as an empty blob, not NULL: NOT NULL columns accept it.
  if (blob.empty()) return check_bind(sqlite3_bind_zeroblob(stmt_, index, 0));
  return check_bind(sqlite3_bind_blob64(stmt_, index, blob.data(), blob.size(), SQLITE_TRANSIENT));
}

Statement& Statement::bind_null(int index) { return check_bind(sqlite3_bind_null(stmt_, index)); }

Result<bool> Statement::step() {
  if (bind_rc_ != SQLITE_OK) return sqlite_error(connection_, bind_rc_, doing_);
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  // sqlite3_step already set the connection's error; reset would repeat it, so take it now.
  Error error = sqlite_error(connection_, sqlite3_extended_errcode(connection_.db), doing_);
  sqlite3_reset(stmt_);
  return error;
}

Status Statement::run() {
  auto row = step();
  if (!row) return row.error();
  if (*row) {
    return make_error(ErrorCode::kIo, std::string(connection_.path) +
                                          ": sqlite: statement returned a row (while " + doing_ +
                                          ")");
  }
  return Status::success();
}

Status Statement::step_row() {
  auto row = step();
  if (!row) return row.error();
  if (!*row) {
    return make_error(ErrorCode::kIo, std::string(connection_.path) +
                                          ": sqlite: query returned no row (while " + doing_ + ")");
  }
  return Status::success();
}

void Statement::reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
  bind_rc_ = SQLITE_OK;
}

std::int64_t Statement::column_int64(int index) const { return sqlite3_column_int64(stmt_, index); }

double Statement::column_double(int index) const { return sqlite3_column_double(stmt_, index); }

std::string Statement::column_text(int index) const {
  const unsigned char* text = sqlite3_column_text(stmt_, index);
  const int size = sqlite3_column_bytes(stmt_, index);
  if (text == nullptr) return {};
  return std::string(reinterpret_cast<const char*>(text), static_cast<std::size_t>(size));
}

ByteView Statement::column_blob(int index) const {
  const void* data = sqlite3_column_blob(stmt_, index);
  const int size = sqlite3_column_bytes(stmt_, index);
  if (data == nullptr || size <= 0) return {};
  return ByteView(static_cast<const std::uint8_t*>(data), static_cast<std::size_t>(size));
}

bool Statement::column_is_null(int index) const {
  return sqlite3_column_type(stmt_, index) == SQLITE_NULL;
}

Result<Transaction> Transaction::begin(const Connection& connection, std::string doing) {
  MOCARC_RETURN_IF_ERROR(exec(connection, "BEGIN IMMEDIATE", doing));
  return Transaction(connection, std::move(doing));
}

Transaction::Transaction(Transaction&& other) noexcept
    : connection_(other.connection_),
      doing_(std::move(other.doing_)),
      open_(std::exchange(other.open_, false)) {}

Transaction::~Transaction() {
  if (!open_) return;
  // Errors are ignored on purpose: after a failed statement SQLite may already have rolled the
  // transaction back, and a destructor has no one to report to.
  sqlite3_exec(connection_.db, "ROLLBACK", nullptr, nullptr, nullptr);
}

Status Transaction::commit() {
  const int rc = sqlite3_exec(connection_.db, "COMMIT", nullptr, nullptr, nullptr);
  if (rc != SQLITE_OK) {
    // A failed COMMIT (SQLITE_BUSY) leaves the transaction open; the destructor rolls it back.
    return sqlite_error(connection_, rc, doing_);
  }
  open_ = false;
  return Status::success();
}

}  // namespace mocarc::store
