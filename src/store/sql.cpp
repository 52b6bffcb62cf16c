#include "store/sql.h"

#include <utility>

namespace mocarc::store {

Status Statement::run() {
  auto row = step();
  if (!row) return row.error();
  if (*row) {
    return make_error(ErrorCode::kIo, impl_->error_prefix() + "statement returned a row (while " +
                                          impl_->doing() + ")");
  }
  return Status::success();
}

Status Statement::step_row() {
  auto row = step();
  if (!row) return row.error();
  if (!*row) {
    return make_error(ErrorCode::kIo, impl_->error_prefix() + "query returned no row (while " +
                                          impl_->doing() + ")");
  }
  return Status::success();
}

Result<Transaction> Transaction::begin(Connection& connection, std::string doing) {
  MOCARC_RETURN_IF_ERROR(connection.begin_write(doing));
  return Transaction(connection, std::move(doing));
}

Result<Transaction> Transaction::begin_read(Connection& connection, std::string doing) {
  MOCARC_RETURN_IF_ERROR(connection.begin_read(doing));
  return Transaction(connection, std::move(doing));
}

Transaction::Transaction(Transaction&& other) noexcept
    : connection_(other.connection_),
      doing_(std::move(other.doing_)),
      open_(std::exchange(other.open_, false)) {}

Transaction::~Transaction() {
  // A read transaction that was never committed changed nothing: rolling it back ends it.
  if (open_) connection_->rollback();
}

Status Transaction::commit() {
  // A failed COMMIT leaves the transaction open; the destructor rolls it back.
  MOCARC_RETURN_IF_ERROR(connection_->commit(doing_));
  open_ = false;
  return Status::success();
}

Status scan_rows(Connection& c, std::string_view sql, std::string_view doing,
                 std::vector<VerifyProblem>& problems,
                 const std::function<void(Statement&)>& on_row) {
  auto q = c.prepare(sql, std::string(doing));
  if (!q) {
    if (q.error().code != ErrorCode::kCorrupt) return q.error();
    problems.push_back({"database", q.error().message});
    return Status::success();
  }
  while (true) {
    auto row = q->step();
    if (!row) {
      if (row.error().code != ErrorCode::kCorrupt) return row.error();
      problems.push_back({"database", row.error().message});
      return Status::success();
    }
    if (!*row) return Status::success();
    on_row(*q);
  }
}

Result<std::int64_t> query_int(Connection& c, std::string_view sql, std::string doing) {
  auto q = c.prepare(sql, std::move(doing));
  if (!q) return q.error();
  MOCARC_RETURN_IF_ERROR(q->step_row());
  return q->column_int64(0);
}

}  // namespace mocarc::store
