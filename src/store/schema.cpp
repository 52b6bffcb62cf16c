#include "store/schema.h"

#include <algorithm>
#include <set>

#include "store/migrations.h"

namespace mocarc::store {

namespace {

Result<std::set<int>> applied_migrations(Connection& c, const std::string& doing) {
  std::set<int> applied;
  auto tracked = c.table_exists("schema_migrations");
  if (!tracked) return tracked.error();
  if (!*tracked) return applied;
  auto q = c.prepare("SELECT version FROM schema_migrations", doing);
  if (!q) return q.error();
  while (true) {
    auto row = q->step();
    if (!row) return row.error();
    if (!*row) break;
    applied.insert(static_cast<int>(q->column_int64(0)));
  }
  return applied;
}

Status check_known(Connection& c, const std::set<int>& applied,
                   const std::vector<Migration>& known) {
  for (int v : applied) {
    const bool found =
        std::any_of(known.begin(), known.end(), [&](const Migration& m) { return m.version == v; });
    if (!found) {
      return make_error(ErrorCode::kCorrupt,
                        c.name() + ": archive has schema migration " + std::to_string(v) +
                            ", which this build of mocarc does not know; use a newer mocarc");
    }
  }
  return Status::success();
}

// An archive with migrations but no archive_format table was written before the format froze.
Status check_released(Connection& c, const std::set<int>& applied) {
  if (applied.empty()) return Status::success();
  auto released = c.table_exists("archive_format");
  if (!released) return released.error();
  if (!*released) {
    return make_error(ErrorCode::kCorrupt,
                      c.name() +
                          ": written by an unreleased mocarc format (layout 2, before the "
                          "archive format was frozen); re-ingest its sources into a new archive");
  }
  auto q = c.prepare("SELECT MAX(version) FROM archive_format", "reading the archive format");
  if (!q) return q.error();
  MOCARC_RETURN_IF_ERROR(q->step_row());
  const std::int64_t version = q->column_int64(0);
  if (version != kArchiveFormat) {
    return make_error(ErrorCode::kCorrupt,
                      c.name() + ": archive format " + std::to_string(version) +
                          ", this build of " + "mocarc reads format " +
                          std::to_string(kArchiveFormat) +
                          (version > kArchiveFormat ? "; use a newer mocarc" : ""));
  }
  return Status::success();
}

}  // namespace

Result<int> migrate(Connection& c) {
  const std::vector<Migration>& known = migrations(c.backend());
  // The common case, an archive that is up to date, reads without taking the write lock.
  auto applied = applied_migrations(c, "reading the applied schema migrations");
  if (!applied) return applied.error();
  MOCARC_RETURN_IF_ERROR(check_released(c, *applied));
  MOCARC_RETURN_IF_ERROR(check_known(c, *applied, known));
  int newest = applied->empty() ? 0 : *applied->rbegin();
  if (applied->size() == known.size()) return newest;

  const std::string doing = "applying schema migrations";
  auto tx = Transaction::begin(c, doing);
  if (!tx) return tx.error();
  MOCARC_RETURN_IF_ERROR(c.lock_schema(doing));
  // Another process may have migrated between our read and our lock.
  auto now_applied = applied_migrations(c, doing);
  if (!now_applied) return now_applied.error();
  MOCARC_RETURN_IF_ERROR(check_known(c, *now_applied, known));
  if (now_applied->empty()) {
    MOCARC_RETURN_IF_ERROR(c.mark_new_archive(doing));
    MOCARC_RETURN_IF_ERROR(c.exec(
        "CREATE TABLE schema_migrations (version INTEGER PRIMARY KEY, file TEXT NOT NULL)", doing));
  }
  for (const Migration& m : known) {
    if (now_applied->count(m.version)) continue;
    const std::string step = "applying schema migration " + std::string(m.file);
    MOCARC_RETURN_IF_ERROR(c.exec(m.sql, step));
    auto record = c.prepare("INSERT INTO schema_migrations(version, file) VALUES (?1, ?2)", step);
    if (!record) return record.error();
    record->bind(1, static_cast<std::int64_t>(m.version)).bind(2, m.file);
    MOCARC_RETURN_IF_ERROR(record->run());
    newest = std::max(newest, m.version);
  }
  MOCARC_RETURN_IF_ERROR(tx->commit());
  return newest;
}

}  // namespace mocarc::store
