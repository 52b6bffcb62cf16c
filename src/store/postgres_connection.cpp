#include "store/postgres_connection.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <thread>
#include <utility>
#include <vector>

#include "store/libpq_library.h"

namespace mocarc::store {

namespace {

// pg_advisory_xact_lock key that serialises schema migrations: "mocarc" in ASCII.
constexpr std::int64_t kSchemaLockKey = 0x6d6f63617263;
// Type OIDs of the parameters we send (pg_type.dat).
constexpr Oid kInt8 = 20, kText = 25, kFloat8 = 701, kBytea = 17;
// Between two attempts of reconnect() while the server restarts.
constexpr auto kReconnectPause = std::chrono::milliseconds(500);
// A server that does not answer (a host that is down) is given up on after this many seconds,
// so that reconnect() keeps to its wait; a connect_timeout in the URI wins.
constexpr const char* kConnectTimeoutS = "10";

// ?1, ?2 ... (the store's placeholders) as $1, $2 ..., outside quoted text and identifiers.
std::string to_dollar_params(std::string_view sql) {
  std::string out;
  out.reserve(sql.size());
  char quote = 0;
  for (std::size_t i = 0; i < sql.size(); ++i) {
    const char ch = sql[i];
    if (quote != 0) {
      if (ch == quote) quote = 0;
    } else if (ch == '\'' || ch == '"') {
      quote = ch;
    } else if (ch == '?' && i + 1 < sql.size() && sql[i + 1] >= '0' && sql[i + 1] <= '9') {
      out += '$';
      continue;
    }
    out += ch;
  }
  return out;
}

// A libpq message on one line: each line break, with the tabs that indent the next line, as one
// space; without its "ERROR:  " or "FATAL:  " prefix.
std::string one_line(const char* message) {
  std::string s;
  for (const char* p = message ? message : ""; *p != 0; ++p) {
    if (*p != '\n') {
      s += *p;
      continue;
    }
    while (p[1] == '\t') ++p;
    if (p[1] != 0) s += ' ';
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  for (const char* prefix : {"ERROR:  ", "FATAL:  "}) {
    if (s.rfind(prefix, 0) == 0) s = s.substr(std::strlen(prefix));
  }
  return s;
}

int hex_value(char ch) {
  if (ch >= '0' && ch <= '9') return ch - '0';
  if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
  if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
  return -1;
}

class PostgresConnection;

class PostgresStatement final : public StatementImpl {
 public:
  PostgresStatement(PostgresConnection& c, const LibPq& pq, std::string sql, std::string doing)
      : c_(c), pq_(pq), sql_(std::move(sql)), doing_(std::move(doing)) {}
  ~PostgresStatement() override { pq_.PQclear(result_); }

  void bind(int index, std::int64_t value) override { set(index, std::to_string(value), kInt8, 0); }
  void bind(int index, double value) override {
    char buffer[64];
    const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
    set(index, ec == std::errc() ? std::string(buffer, end) : std::string("NaN"), kFloat8, 0);
  }
  void bind(int index, std::string_view text) override { set(index, std::string(text), kText, 0); }
  void bind_blob(int index, ByteView blob) override {
    set(index, std::string(reinterpret_cast<const char*>(blob.data()), blob.size()), kBytea, 1);
  }
  void bind_null(int index) override {
    set(index, {}, 0, 0);
    if (index >= 1) params_[static_cast<std::size_t>(index - 1)].null = true;
  }

  Result<bool> step() override;
  void reset() override {
    pq_.PQclear(result_);
    result_ = nullptr;
    row_ = -1;
    params_.clear();
  }
  std::int64_t column_int64(int index) const override {
    const char* v = value(index);
    std::int64_t out = 0;
    std::from_chars(v, v + std::strlen(v), out);
    return out;
  }
  double column_double(int index) const override {
    const char* v = value(index);
    return std::strtod(v, nullptr);  // "Infinity" and "NaN" as PostgreSQL writes them
  }
  std::string column_text(int index) const override { return value(index); }
  ByteView column_blob(int index) const override;
  bool column_is_null(int index) const override {
    return pq_.PQgetisnull(result_, row_, index) != 0;
  }
  std::string error_prefix() const override;
  const std::string& doing() const override { return doing_; }

 private:
  // A parameter never bound (a gap in ?1..?n that the SQL does not use) is a NULL of type
  // text: PostgreSQL wants a type for every parameter up to the highest.
  struct Param {
    std::string value;
    Oid type = kText;
    int format = 0;
    bool null = true;
  };
  void set(int index, std::string value, Oid type, int format) {
    if (index < 1) return;
    if (params_.size() < static_cast<std::size_t>(index)) params_.resize(index);
    params_[static_cast<std::size_t>(index - 1)] = Param{std::move(value), type, format, false};
  }
  const char* value(int index) const { return pq_.PQgetvalue(result_, row_, index); }

  PostgresConnection& c_;
  const LibPq& pq_;
  std::string sql_;
  std::string doing_;
  std::vector<Param> params_;
  PGresult* result_ = nullptr;
  int row_ = -1;
  mutable std::vector<Bytes> blobs_;  // the current row's decoded bytea columns
};

class PostgresConnection final : public Connection {
 public:
  PostgresConnection(const LibPq& pq, PGconn* conn, std::string name)
      : pq_(pq), conn_(conn), name_(std::move(name)) {}
  ~PostgresConnection() override { pq_.PQfinish(conn_); }

  Backend backend() const override { return Backend::kPostgres; }
  const std::string& name() const override { return name_; }
  PGconn* conn() const { return conn_; }
  // After the server went away (a restart), a statement outside a transaction tries once to
  // connect again; one inside fails, since the server rolled its transaction back, and the
  // caller's transaction is retried (after reconnect()) or reported. False when still not
  // connected: then PQerrorMessage says why (better than "no connection to the server").
  bool reconnect_if_lost() {
    if (in_transaction_ || pq_.PQstatus(conn_) == CONNECTION_OK) return true;
    pq_.PQreset(conn_);
    return pq_.PQstatus(conn_) == CONNECTION_OK && configure();
  }
  Status reconnect(std::chrono::milliseconds wait) override {
    in_transaction_ = false;
    const auto deadline = std::chrono::steady_clock::now() + wait;
    while (true) {
      pq_.PQreset(conn_);
      if (pq_.PQstatus(conn_) == CONNECTION_OK && configure()) return Status::success();
      const auto left = deadline - std::chrono::steady_clock::now();
      if (left <= std::chrono::steady_clock::duration::zero()) break;
      std::this_thread::sleep_for(
          std::min<std::chrono::steady_clock::duration>(left, kReconnectPause));
    }
    return make_error(
        ErrorCode::kConnectionLost,
        name_ + ": postgres: the server did not come back within " +
            std::to_string(std::chrono::duration_cast<std::chrono::seconds>(wait).count()) +
            " s: " + one_line(pq_.PQerrorMessage(conn_)));
  }
  // What every connection gets, again after PQreset (a new session: the old one's settings are
  // gone). PQexec, not exec: exec may reconnect, which configures.
  Status configure() {
    // NOTICEs (such as "relation already exists, skipping") would go to stderr.
    pq_.PQsetNoticeProcessor(
        conn_, [](void*, const char*) {}, nullptr);
    PGresult* result = pq_.PQexec(conn_, "SET client_min_messages = warning");
    Status st = pq_.PQresultStatus(result) == PGRES_COMMAND_OK
                    ? Status::success()
                    : Status(error("setting connection options", result));
    pq_.PQclear(result);
    return st;
  }

  Error error(std::string_view doing, const PGresult* result) const {
    const char* state = result ? pq_.PQresultErrorField(result, PG_DIAG_SQLSTATE) : nullptr;
    const std::string message =
        one_line(result && *pq_.PQresultErrorMessage(result) ? pq_.PQresultErrorMessage(result)
                                                             : pq_.PQerrorMessage(conn_));
    ErrorCode code = ErrorCode::kIo;
    std::string what;
    if (state && std::strncmp(state, "XX001", 5) == 0) code = ErrorCode::kCorrupt;
    // A failed statement on a connection libpq now finds broken: the server went away (a
    // restart), not a statement the server refused (a constraint), which leaves it CONNECTION_OK.
    if (pq_.PQstatus(conn_) == CONNECTION_BAD) {
      code = ErrorCode::kConnectionLost;
      what = "the connection to the server was lost: ";
    }
    return make_error(
        code, name_ + ": postgres: " + what + message + " (while " + std::string(doing) + ")");
  }

  Result<Statement> prepare(std::string_view sql, std::string doing) override {
    return Statement(
        std::make_unique<PostgresStatement>(*this, pq_, to_dollar_params(sql), std::move(doing)));
  }
  Status exec(std::string_view sql, std::string_view doing) override {
    if (!reconnect_if_lost()) return error(doing, nullptr);
    const std::string text(sql);
    PGresult* result = pq_.PQexec(conn_, text.c_str());
    const ExecStatusType status = pq_.PQresultStatus(result);
    if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) {
      Error e = error(doing, result);
      pq_.PQclear(result);
      return e;
    }
    pq_.PQclear(result);
    return Status::success();
  }
  Status begin_write(std::string_view doing) override { return begin("BEGIN", doing); }
  Status begin_read(std::string_view doing) override {
    return begin("BEGIN ISOLATION LEVEL REPEATABLE READ, READ ONLY", doing);
  }
  Status commit(std::string_view doing) override {
    MOCARC_RETURN_IF_ERROR(exec("COMMIT", doing));
    in_transaction_ = false;
    return Status::success();
  }
  void rollback() noexcept override {
    in_transaction_ = false;
    if (pq_.PQstatus(conn_) != CONNECTION_OK) return;
    pq_.PQclear(pq_.PQexec(conn_, "ROLLBACK"));
  }
  Status lock_schema(std::string_view doing) override {
    return exec("SELECT pg_advisory_xact_lock(" + std::to_string(kSchemaLockKey) + ")", doing);
  }
  Result<bool> table_exists(std::string_view table) override {
    auto q = prepare(
        "SELECT COUNT(*) FROM pg_tables WHERE schemaname = current_schema() AND tablename = ?1",
        "reading the schema");
    if (!q) return q.error();
    q->bind(1, table);
    MOCARC_RETURN_IF_ERROR(q->step_row());
    return q->column_int64(0) > 0;
  }
  Status mark_new_archive(std::string_view) override { return Status::success(); }

  std::string glob_condition(std::string_view column, int param) const override {
    return std::string(column) + " ~ ?" + std::to_string(param);
  }
  std::string glob_parameter(const std::string& glob) const override;
  std::string clip_metadata_expression() const override {
    // Each column's datum as stored; the tuple header, alignment and TOAST pointers are the
    // database's overhead in the report.
    std::string sum;
    static constexpr const char* kColumns[] = {
        "name",          "collection_id",     "skeleton_id",    "skeleton_rank",  "frames",
        "frame_time_s",  "channels",          "raw_f32_bytes",  "source_path",    "source_format",
        "source_hash",   "source_bytes",      "units",          "units_detected", "codec",
        "codec_variant", "error_target_kind", "error_target",   "shell_distance", "tolerance_cap",
        "max_err",       "mean_err",          "metric_max_err", "distortion",     "ingested_at"};
    for (const char* column : kColumns) {
      sum += (sum.empty() ? "(" : " + ") + std::string("pg_column_size(c.") + column + ")";
    }
    return sum + ")";
  }
  Result<Bytes> read_body_span(std::int64_t clip_id, std::int64_t offset, std::int64_t size,
                               std::string_view doing) override {
    auto q = prepare(
        "SELECT substring(body FROM CAST(?2 AS integer) FOR CAST(?3 AS integer)), length(body)"
        " FROM clips WHERE id = ?1",
        std::string(doing));
    if (!q) return q.error();
    q->bind(1, clip_id).bind(2, offset + 1).bind(3, size);
    auto row = q->step();
    if (!row) return row.error();
    if (!*row)
      return make_error(ErrorCode::kNotFound, "no clip with id " + std::to_string(clip_id));
    const std::int64_t length = q->column_int64(1);
    if (offset < 0 || size < 0 || offset > length || size > length - offset) {
      return make_error(ErrorCode::kCorrupt, name_ + ": clip " + std::to_string(clip_id) +
                                                 ": its block index points at " +
                                                 std::to_string(offset) + "+" +
                                                 std::to_string(size) + ", past its body of " +
                                                 std::to_string(length) + " bytes");
    }
    const ByteView span = q->column_blob(0);
    return Bytes(span.begin(), span.end());
  }
  Result<BackendUsage> usage() override;
  Status begin(const char* sql, std::string_view doing) {
    MOCARC_RETURN_IF_ERROR(exec(sql, doing));
    in_transaction_ = true;
    return Status::success();
  }
  Status check_integrity(std::vector<VerifyProblem>&) override {
    // PostgreSQL checks its pages (checksums where initdb enabled them) and enforces the
    // foreign keys itself; verify checks every stored blob.
    return Status::success();
  }

 private:
  const LibPq& pq_;
  PGconn* conn_;
  std::string name_;
  // Ours, not PQtransactionStatus: on a lost connection that is PQTRANS_UNKNOWN, whether or not
  // a transaction was open.
  bool in_transaction_ = false;
};

Result<bool> PostgresStatement::step() {
  if (result_ == nullptr) {
    if (!c_.reconnect_if_lost()) return c_.error(doing_, nullptr);
    std::vector<const char*> values;
    std::vector<int> lengths, formats;
    std::vector<Oid> types;
    for (const Param& p : params_) {
      values.push_back(p.null ? nullptr : p.value.data());
      lengths.push_back(static_cast<int>(p.value.size()));
      formats.push_back(p.format);
      types.push_back(p.type);
    }
    result_ = pq_.PQexecParams(c_.conn(), sql_.c_str(), static_cast<int>(params_.size()),
                               types.data(), values.data(), lengths.data(), formats.data(), 0);
    const ExecStatusType status = pq_.PQresultStatus(result_);
    if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) {
      Error e = c_.error(doing_, result_);
      pq_.PQclear(result_);
      result_ = nullptr;
      return e;
    }
    row_ = -1;
  }
  blobs_.clear();
  if (row_ + 1 < pq_.PQntuples(result_)) {
    ++row_;
    return true;
  }
  return false;
}

ByteView PostgresStatement::column_blob(int index) const {
  if (pq_.PQgetisnull(result_, row_, index)) return {};
  // bytea in text results is hex: "\x0a1b...".
  const char* v = pq_.PQgetvalue(result_, row_, index);
  const int length = pq_.PQgetlength(result_, row_, index);
  if (blobs_.size() <= static_cast<std::size_t>(index)) blobs_.resize(index + 1);
  Bytes& out = blobs_[static_cast<std::size_t>(index)];
  out.clear();
  if (length >= 2 && v[0] == '\\' && v[1] == 'x') {
    out.reserve(static_cast<std::size_t>(length - 2) / 2);
    for (int i = 2; i + 1 < length; i += 2) {
      const int hi = hex_value(v[i]), lo = hex_value(v[i + 1]);
      if (hi < 0 || lo < 0) break;
      out.push_back(static_cast<std::uint8_t>(hi * 16 + lo));
    }
  }
  return out;
}

std::string PostgresStatement::error_prefix() const { return c_.name() + ": postgres: "; }

std::string PostgresConnection::glob_parameter(const std::string& glob) const {
  // SQLite GLOB semantics as an anchored POSIX regular expression: * and ? outside sets, sets
  // as they are (a leading ^ negates in both), every other character literal.
  std::string re = "^";
  for (std::size_t i = 0; i < glob.size(); ++i) {
    const char ch = glob[i];
    if (ch == '*') {
      re += ".*";
    } else if (ch == '?') {
      re += '.';
    } else if (ch == '[') {
      std::size_t j = i + 1;
      std::string set = "[";
      if (j < glob.size() && glob[j] == '^') set += glob[j++];
      if (j < glob.size() && glob[j] == ']') set += glob[j++];
      while (j < glob.size() && glob[j] != ']') {
        if (glob[j] == '\\') set += '\\';
        set += glob[j++];
      }
      re += set + "]";
      i = j;
    } else {
      if (std::strchr(".^$|()+{}\\[]", ch) != nullptr) re += '\\';
      re += ch;
    }
  }
  return re + "$";
}

Result<BackendUsage> PostgresConnection::usage() {
  BackendUsage out;
  auto block =
      prepare("SELECT current_setting('block_size')::bigint", "reading the storage report");
  if (!block) return block.error();
  MOCARC_RETURN_IF_ERROR(block->step_row());
  out.detail.page_size = block->column_int64(0);
  // Each of the archive's tables with its TOAST table and indexes.
  auto q = prepare(
      "SELECT c.relname, pg_relation_size(c.oid), pg_indexes_size(c.oid),"
      " COALESCE(pg_total_relation_size(NULLIF(c.reltoastrelid, 0)), 0)"
      " FROM pg_class c JOIN pg_namespace n ON n.oid = c.relnamespace"
      " WHERE n.nspname = current_schema() AND c.relkind = 'r' ORDER BY c.relname",
      "reading the storage report");
  if (!q) return q.error();
  while (true) {
    auto row = q->step();
    if (!row) return row.error();
    if (!*row) break;
    const std::string table = q->column_text(0);
    const std::int64_t heap = q->column_int64(1), indexes = q->column_int64(2),
                       toast = q->column_int64(3);
    out.detail.btrees.push_back({table, false, heap / out.detail.page_size, heap, 0, 0});
    if (indexes > 0)
      out.detail.btrees.push_back(
          {table + " indexes", true, indexes / out.detail.page_size, indexes, 0, 0});
    if (toast > 0)
      out.detail.btrees.push_back(
          {table + " toast", false, toast / out.detail.page_size, toast, 0, 0});
    out.total_bytes += heap + indexes + toast;
  }
  out.detail.page_count = out.total_bytes / out.detail.page_size;
  out.detail.main_file_bytes = out.total_bytes;
  return out;
}

}  // namespace

bool is_postgres_uri(const std::string& target) {
  return target.rfind("postgresql://", 0) == 0 || target.rfind("postgres://", 0) == 0;
}

std::string redact_uri(const std::string& uri) {
  const std::size_t scheme = uri.find("://");
  if (scheme == std::string::npos) return uri;
  const std::size_t start = scheme + 3;
  const std::size_t end = uri.find_first_of("/?", start);
  const std::string authority = uri.substr(start, end == std::string::npos ? end : end - start);
  std::string rest = end == std::string::npos ? "" : uri.substr(end);
  // A password may also come as a query parameter.
  for (std::size_t at = rest.find("password="); at != std::string::npos;
       at = rest.find("password=", at + 1)) {
    if (at > 0 && rest[at - 1] != '?' && rest[at - 1] != '&') continue;
    const std::size_t value_end = rest.find('&', at);
    rest.replace(at + 9, value_end == std::string::npos ? std::string::npos : value_end - at - 9,
                 "***");
  }
  const std::size_t userinfo_end = authority.rfind('@');
  if (userinfo_end == std::string::npos) return uri.substr(0, start) + authority + rest;
  const std::string userinfo = authority.substr(0, userinfo_end);
  const std::string user = userinfo.substr(0, userinfo.find(':'));
  return uri.substr(0, start) + user + authority.substr(userinfo_end) + rest;
}

Result<std::unique_ptr<Connection>> open_postgres(const std::string& uri) {
  const std::string name = redact_uri(uri);
  // Parameters are taken in order, the last value of one kept: the URI's own connect_timeout,
  // expanded from dbname, wins over ours.
  const char* keywords[] = {"connect_timeout", "dbname", nullptr};
  const char* values[] = {kConnectTimeoutS, uri.c_str(), nullptr};
  auto loaded = load_libpq();
  if (!loaded) return make_error(loaded.error().code, name + ": " + loaded.error().message);
  const LibPq* pq = *loaded;
  PGconn* conn = pq->PQconnectdbParams(keywords, values, /*expand_dbname=*/1);
  auto c = std::make_unique<PostgresConnection>(*pq, conn, name);
  if (conn == nullptr || pq->PQstatus(conn) != CONNECTION_OK) {
    return make_error(ErrorCode::kIo,
                      name + ": postgres: cannot connect: " +
                          one_line(conn ? pq->PQerrorMessage(conn) : "out of memory"));
  }
  MOCARC_RETURN_IF_ERROR(c->configure());
  return std::unique_ptr<Connection>(std::move(c));
}

}  // namespace mocarc::store
