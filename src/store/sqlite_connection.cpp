#include "store/sqlite_connection.h"

#include <sqlite3.h>

#include <filesystem>
#include <utility>

#include "store/record_bytes.h"

namespace mocarc::store {

namespace {

constexpr int kBusyTimeoutMs = 10000;

std::string hex32(std::uint32_t v) {
  static const char* digits = "0123456789abcdef";
  std::string s = "0x";
  for (int shift = 28; shift >= 0; shift -= 4) s += digits[(v >> shift) & 0xf];
  return s;
}

Error corrupt(std::string message) { return make_error(ErrorCode::kCorrupt, std::move(message)); }

class SqliteConnection;

// kIo for most failures; kCorrupt when SQLite says the file itself is damaged or not a database.
Error sqlite_error(sqlite3* db, const std::string& path, int rc, std::string_view doing) {
  const int primary = rc & 0xff;
  const ErrorCode code = (primary == SQLITE_CORRUPT || primary == SQLITE_NOTADB)
                             ? ErrorCode::kCorrupt
                             : ErrorCode::kIo;
  // sqlite3_errmsg describes the connection's latest failure, which is this one except for
  // bind misuse; sqlite3_errstr always matches the code.
  const bool latest =
      db != nullptr && (sqlite3_extended_errcode(db) == rc || sqlite3_errcode(db) == rc);
  const char* message = latest ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  return make_error(code, path + ": sqlite: " + message + " (while " + std::string(doing) + ")");
}

class SqliteStatement final : public StatementImpl {
 public:
  SqliteStatement(sqlite3* db, const std::string& path, sqlite3_stmt* stmt, std::string doing)
      : db_(db), path_(path), stmt_(stmt), doing_(std::move(doing)) {}
  ~SqliteStatement() override { sqlite3_finalize(stmt_); }

  void bind(int index, std::int64_t value) override {
    check(sqlite3_bind_int64(stmt_, index, value));
  }
  void bind(int index, double value) override { check(sqlite3_bind_double(stmt_, index, value)); }
  void bind(int index, std::string_view text) override {
    check(
        sqlite3_bind_text64(stmt_, index, text.data(), text.size(), SQLITE_TRANSIENT, SQLITE_UTF8));
  }
  void bind_blob(int index, ByteView blob) override {
    // A zero-length blob is bound as an empty blob, not NULL: NOT NULL columns accept it.
    if (blob.empty()) return check(sqlite3_bind_zeroblob(stmt_, index, 0));
    check(sqlite3_bind_blob64(stmt_, index, blob.data(), blob.size(), SQLITE_TRANSIENT));
  }
  void bind_null(int index) override { check(sqlite3_bind_null(stmt_, index)); }

  Result<bool> step() override {
    if (bind_rc_ != SQLITE_OK) return sqlite_error(db_, path_, bind_rc_, doing_);
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    // sqlite3_step already set the connection's error; reset would repeat it, so take it now.
    Error error = sqlite_error(db_, path_, sqlite3_extended_errcode(db_), doing_);
    sqlite3_reset(stmt_);
    return error;
  }
  void reset() override {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
    bind_rc_ = SQLITE_OK;
  }
  std::int64_t column_int64(int index) const override { return sqlite3_column_int64(stmt_, index); }
  double column_double(int index) const override { return sqlite3_column_double(stmt_, index); }
  std::string column_text(int index) const override {
    const unsigned char* text = sqlite3_column_text(stmt_, index);
    const int size = sqlite3_column_bytes(stmt_, index);
    if (text == nullptr) return {};
    return std::string(reinterpret_cast<const char*>(text), static_cast<std::size_t>(size));
  }
  ByteView column_blob(int index) const override {
    const void* data = sqlite3_column_blob(stmt_, index);
    const int size = sqlite3_column_bytes(stmt_, index);
    if (data == nullptr || size <= 0) return {};
    return ByteView(static_cast<const std::uint8_t*>(data), static_cast<std::size_t>(size));
  }
  bool column_is_null(int index) const override {
    return sqlite3_column_type(stmt_, index) == SQLITE_NULL;
  }
  std::string error_prefix() const override { return path_ + ": sqlite: "; }
  const std::string& doing() const override { return doing_; }

 private:
  void check(int rc) {
    if (rc != SQLITE_OK && bind_rc_ == SQLITE_OK) bind_rc_ = rc;
  }
  sqlite3* db_;
  const std::string& path_;
  sqlite3_stmt* stmt_;
  std::string doing_;
  int bind_rc_ = SQLITE_OK;
};

class SqliteConnection final : public Connection {
 public:
  SqliteConnection(sqlite3* db, std::string path) : db_(db), path_(std::move(path)) {}
  ~SqliteConnection() override { sqlite3_close_v2(db_); }

  Backend backend() const override { return Backend::kSqlite; }
  const std::string& name() const override { return path_; }
  bool in_memory() const { return path_ == ":memory:" || path_.empty(); }
  sqlite3* db() const { return db_; }

  Result<Statement> prepare(std::string_view sql, std::string doing) override {
    sqlite3_stmt* stmt = nullptr;
    const int rc =
        sqlite3_prepare_v2(db_, sql.data(), static_cast<int>(sql.size()), &stmt, nullptr);
    if (rc != SQLITE_OK) {
      sqlite3_finalize(stmt);
      return sqlite_error(db_, path_, rc, doing);
    }
    return Statement(std::make_unique<SqliteStatement>(db_, path_, stmt, std::move(doing)));
  }
  Status exec(std::string_view sql, std::string_view doing) override {
    const std::string text(sql);
    const int rc = sqlite3_exec(db_, text.c_str(), nullptr, nullptr, nullptr);
    if (rc != SQLITE_OK) return sqlite_error(db_, path_, rc, doing);
    return Status::success();
  }
  Status begin_write(std::string_view doing) override { return exec("BEGIN IMMEDIATE", doing); }
  Status begin_read(std::string_view doing) override { return exec("BEGIN", doing); }
  Status commit(std::string_view doing) override { return exec("COMMIT", doing); }
  void rollback() noexcept override {
    // After a failed statement SQLite may already have rolled back: the error is ignored.
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  Status reconnect(std::chrono::milliseconds) override { return Status::success(); }
  Status lock_schema(std::string_view) override { return Status::success(); }
  Result<bool> table_exists(std::string_view table) override {
    auto q = prepare("SELECT COUNT(*) FROM sqlite_master WHERE type = 'table' AND name = ?1",
                     "reading the schema");
    if (!q) return q.error();
    q->bind(1, table);
    MOCARC_RETURN_IF_ERROR(q->step_row());
    return q->column_int64(0) > 0;
  }
  Status mark_new_archive(std::string_view doing) override {
    return exec("PRAGMA application_id = " + std::to_string(kApplicationId), doing);
  }

  std::string glob_condition(std::string_view column, int param) const override {
    return std::string(column) + " GLOB ?" + std::to_string(param);
  }
  std::string glob_parameter(const std::string& glob) const override { return glob; }
  std::string clip_metadata_expression() const override {
    // The row's record as SQLite stores it (record_bytes.h), the two blobs at their length.
    return "mocarc_record_bytes(NULL, c.name, c.collection_id, c.skeleton_id, c.skeleton_rank,"
           " c.frames,"
           " c.frame_time_s, c.channels, c.raw_f32_bytes, c.source_path, c.source_format,"
           " c.source_hash, c.source_bytes, c.units, c.units_detected, c.codec, c.codec_variant,"
           " c.error_target_kind, c.error_target, c.shell_distance, c.tolerance_cap, c.max_err,"
           " c.mean_err, c.metric_max_err, c.distortion, c.ingested_at,"
           " zeroblob(length(c.block_index)), zeroblob(length(c.body)))"
           " - length(c.block_index) - length(c.body)";
  }

  Result<Bytes> read_body_span(std::int64_t clip_id, std::int64_t offset, std::int64_t size,
                               std::string_view doing) override {
    // Incremental blob I/O copies only the span (it follows the overflow chain to the offset,
    // but never copies the rest of the body).
    sqlite3_blob* blob = nullptr;
    int rc = sqlite3_blob_open(db_, "main", "clips", "body", clip_id, 0, &blob);
    if (rc != SQLITE_OK) {
      sqlite3_blob_close(blob);
      if (rc == SQLITE_ERROR) {
        return make_error(ErrorCode::kNotFound, "no clip with id " + std::to_string(clip_id));
      }
      return sqlite_error(db_, path_, rc, doing);
    }
    const std::int64_t length = sqlite3_blob_bytes(blob);
    if (offset < 0 || size < 0 || offset > length || size > length - offset) {
      sqlite3_blob_close(blob);
      return corrupt(path_ + ": clip " + std::to_string(clip_id) + ": its block index points at " +
                     std::to_string(offset) + "+" + std::to_string(size) + ", past its body of " +
                     std::to_string(length) + " bytes");
    }
    Bytes out(static_cast<std::size_t>(size));
    rc = size > 0
             ? sqlite3_blob_read(blob, out.data(), static_cast<int>(size), static_cast<int>(offset))
             : SQLITE_OK;
    sqlite3_blob_close(blob);
    if (rc != SQLITE_OK) return sqlite_error(db_, path_, rc, doing);
    return out;
  }

  Result<BackendUsage> usage() override;
  Status check_integrity(std::vector<VerifyProblem>& problems) override;

 private:
  sqlite3* db_;
  std::string path_;
};

Result<std::int64_t> pragma_int(Connection& c, const std::string& pragma, std::string doing) {
  return query_int(c, "PRAGMA " + pragma, std::move(doing));
}

Result<BackendUsage> SqliteConnection::usage() {
  BackendUsage out;
  SqliteUsage& usage = out.detail;
  const char* doing = "reading the storage report";
  auto page_size = pragma_int(*this, "page_size", doing);
  if (!page_size) return page_size.error();
  auto page_count = pragma_int(*this, "page_count", doing);
  if (!page_count) return page_count.error();
  auto freelist = pragma_int(*this, "freelist_count", doing);
  if (!freelist) return freelist.error();
  usage.page_size = *page_size;
  usage.page_count = *page_count;
  usage.freelist_pages = *freelist;
  // b-trees where this SQLite has dbstat (Debian's does): one without it fails to prepare.
  auto q = prepare(
      "SELECT d.name, COALESCE(m.type, 'table'), COUNT(*), SUM(d.pgsize), SUM(d.payload),"
      " SUM(d.unused) FROM dbstat d LEFT JOIN sqlite_master m ON m.name = d.name"
      " GROUP BY d.name ORDER BY SUM(d.pgsize) DESC, d.name",
      doing);
  if (q) {
    usage.dbstat = true;
    std::int64_t btree_pages = 0;
    while (true) {
      auto row = q->step();
      if (!row) return row.error();
      if (!*row) break;
      SqliteBtreeUsage b;
      b.name = q->column_text(0);
      b.index = q->column_text(1) == "index";
      b.pages = q->column_int64(2);
      b.bytes = q->column_int64(3);
      b.payload_bytes = q->column_int64(4);
      b.unused_bytes = q->column_int64(5);
      btree_pages += b.pages;
      usage.btrees.push_back(std::move(b));
    }
    usage.other_pages = usage.page_count - usage.freelist_pages - btree_pages;
  }
  if (!in_memory()) {
    std::error_code ec;
    const auto main_bytes = std::filesystem::file_size(path_, ec);
    if (!ec) usage.main_file_bytes = static_cast<std::int64_t>(main_bytes);
    const auto wal_bytes = std::filesystem::file_size(path_ + "-wal", ec);
    if (!ec) usage.wal_file_bytes = static_cast<std::int64_t>(wal_bytes);
    out.total_bytes = usage.main_file_bytes + usage.wal_file_bytes;
  }
  return out;
}

Status SqliteConnection::check_integrity(std::vector<VerifyProblem>& problems) {
  MOCARC_RETURN_IF_ERROR(scan_rows(*this, "PRAGMA integrity_check", "checking database integrity",
                                   problems, [&](Statement& q) {
                                     const std::string line = q.column_text(0);
                                     if (line != "ok")
                                       problems.push_back({"database", "integrity check: " + line});
                                   }));
  return scan_rows(
      *this, "PRAGMA foreign_key_check", "checking foreign keys", problems, [&](Statement& q) {
        problems.push_back({"database", "row " + std::to_string(q.column_int64(1)) + " of table " +
                                            q.column_text(0) + " refers to a missing row of " +
                                            q.column_text(2)});
      });
}

Status prepare_connection(SqliteConnection& c);

// Checks that the file is an archive of this layout, or empty, and sets the connection's
// pragmas.
Status prepare_file(SqliteConnection& c) {
  sqlite3_busy_timeout(c.db(), kBusyTimeoutMs);
  sqlite3_extended_result_codes(c.db(), 1);
  MOCARC_RETURN_IF_ERROR(register_record_bytes(c.db()));
  const std::string& path = c.name();
  // The first read of the file: a file that is not SQLite fails here with SQLITE_NOTADB.
  auto application_id = pragma_int(c, "application_id", "reading the application id");
  if (!application_id) {
    if (application_id.error().code == ErrorCode::kCorrupt) {
      return corrupt(path + ": not a mocarc archive: the file is not an SQLite database (" +
                     application_id.error().message + ")");
    }
    return application_id.error();
  }
  const auto app_id = static_cast<std::int32_t>(*application_id);
  if (app_id == kUnreleasedApplicationId) {
    return corrupt(path +
                   ": written by an unreleased mocarc format (layout 1, before clip bodies); "
                   "re-ingest its sources into a new archive");
  }
  if (app_id != 0 && app_id != kApplicationId) {
    return corrupt(path + ": not a mocarc archive: its SQLite application_id is " +
                   hex32(static_cast<std::uint32_t>(app_id)) + ", a mocarc archive has " +
                   hex32(static_cast<std::uint32_t>(kApplicationId)) + " (\"MCA2\")");
  }
  if (app_id == 0) {
    // application_id is set in the transaction that creates the schema, so a database without
    // it that holds anything belongs to another program: do not add tables to it.
    auto objects = query_int(c, "SELECT COUNT(*) FROM sqlite_master", "reading the schema");
    if (!objects) return objects.error();
    // Another process may have created the archive between the two reads: then it is ours.
    auto again = pragma_int(c, "application_id", "reading the application id");
    if (!again) return again.error();
    if (*objects != 0 && static_cast<std::int32_t>(*again) == kApplicationId) {
      return prepare_connection(c);
    }
    if (*objects != 0) {
      return corrupt(path + ": not a mocarc archive: an SQLite database of another program (" +
                     std::to_string(*objects) + " schema objects, no mocarc application_id)");
    }
    // Takes effect only before the file's first page is written.
    MOCARC_RETURN_IF_ERROR(c.exec("PRAGMA page_size = " + std::to_string(kNewArchivePageSize),
                                  "setting the page size"));
  }
  return prepare_connection(c);
}

// WAL, foreign keys and the sync level, on a file that is an archive of this layout or empty.
Status prepare_connection(SqliteConnection& c) {
  const std::string& path = c.name();
  if (!c.in_memory()) {
    // WAL lets readers run while a writer commits; NORMAL sync is durable at checkpoints and
    // never corrupts the file in WAL mode.
    auto q = c.prepare("PRAGMA journal_mode = WAL", "switching to WAL journal mode");
    if (!q) return q.error();
    MOCARC_RETURN_IF_ERROR(q->step_row());
    const std::string mode = q->column_text(0);
    if (mode != "wal") {
      return make_error(ErrorCode::kIo, path + ": sqlite: journal mode is '" + mode +
                                            "', not 'wal' (while switching to WAL journal mode)");
    }
  }
  MOCARC_RETURN_IF_ERROR(c.exec("PRAGMA foreign_keys = ON; PRAGMA synchronous = NORMAL",
                                "setting connection options"));
  auto foreign_keys = pragma_int(c, "foreign_keys", "checking foreign key support");
  if (!foreign_keys) return foreign_keys.error();
  if (*foreign_keys != 1) {
    return make_error(ErrorCode::kIo, path + ": sqlite: this SQLite does not enforce foreign keys");
  }
  return Status::success();
}

}  // namespace

Result<std::unique_ptr<Connection>> open_sqlite(const std::string& path, bool must_exist) {
  const bool in_memory = path == ":memory:" || path.empty();
  if (must_exist && !in_memory && !std::filesystem::exists(path)) {
    return make_error(ErrorCode::kNotFound, path + ": no such archive (mocarc ingest creates one)");
  }
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(
      path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr);
  // The connection owns the handle from here on, so that every failure below closes it.
  auto c = std::make_unique<SqliteConnection>(db, path);
  if (rc != SQLITE_OK) return sqlite_error(db, path, rc, "opening the archive");
  MOCARC_RETURN_IF_ERROR(prepare_file(*c));
  return std::unique_ptr<Connection>(std::move(c));
}

}  // namespace mocarc::store
