#include "store/archive.h"

#include <sqlite3.h>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <set>
#include <utility>

#include "core/blob.h"
#include "core/hash.h"
#include "store/block_rows.h"
#include "store/migrations.h"
#include "store/record_bytes.h"
#include "store/search_feature_rows.h"
#include "store/statement.h"

namespace mocarc::store {

namespace {

constexpr int kBusyTimeoutMs = 5000;
// Rounds of measure_metadata: a round changes the row's size only when one of its two numbers
// crosses a size step of the record format (2^7, 2^15, 2^23, ...), so three suffice; more
// means a defect.
constexpr int kMetadataRounds = 6;

std::string hex64(std::uint64_t v) {
  char text[19];
  std::snprintf(text, sizeof text, "0x%016llx", static_cast<unsigned long long>(v));
  return text;
}

std::string hex32(std::uint32_t v) {
  char text[11];
  std::snprintf(text, sizeof text, "0x%08x", v);
  return text;
}

std::string clip_label(const std::string& collection, const std::string& name) {
  return collection + "/" + name;
}

// The framing of a stored blob of any kind: magic, size and framing checksum are checked by
// open_blob with the kind and version the blob itself declares (core/blob.h layout: magic,
// u16 version, u16 kind, u32 size, u64 checksum, little-endian).
struct Framing {
  std::uint16_t kind = 0;
  std::uint16_t format_version = 0;
};

Result<Framing> check_framing(ByteView blob, const std::string& what) {
  if (blob.size() < kBlobHeaderBytes) {
    return make_error(ErrorCode::kCorrupt, what + ": " + std::to_string(blob.size()) +
                                               " bytes is too short for a framed blob (header of " +
                                               std::to_string(kBlobHeaderBytes) + " bytes)");
  }
  const auto u16_at = [&](std::size_t at) {
    return static_cast<std::uint16_t>(blob[at] | (blob[at + 1] << 8));
  };
  Framing framing{u16_at(6), u16_at(4)};
  auto opened = open_blob(blob, static_cast<BlobKind>(framing.kind),
                          std::numeric_limits<std::uint16_t>::max(), what);
  if (!opened) return opened.error();
  return framing;
}

// Sets the clip's metadata_bytes to its rows' measured size (schema/004_exact_metadata.sql) and
// stored_bytes to `payload_bytes` plus that. The row holds both numbers, so its size depends on
// them: repeated until it no longer changes.
Status measure_metadata(const Connection& c, std::int64_t clip_id, std::int64_t payload_bytes,
                        const std::string& doing) {
  auto measure = Statement::prepare(
      c, "SELECT metadata_bytes FROM clip_metadata_bytes WHERE clip_id = ?1", doing);
  if (!measure) return measure.error();
  auto update = Statement::prepare(
      c, "UPDATE clips SET metadata_bytes = ?2, stored_bytes = ?3 WHERE id = ?1", doing);
  if (!update) return update.error();
  std::int64_t recorded = 0;  // what the row holds now
  for (int round = 0; round < kMetadataRounds; ++round) {
    measure->reset();
    measure->bind(1, clip_id);
    MOCARC_RETURN_IF_ERROR(measure->step_row());
    const std::int64_t measured = measure->column_int64(0);
    measure->reset();  // done reading before the row changes
    if (measured == recorded) return Status::success();
    update->reset();
    update->bind(1, clip_id).bind(2, measured).bind(3, payload_bytes + measured);
    MOCARC_RETURN_IF_ERROR(update->run());
    recorded = measured;
  }
  return make_error(ErrorCode::kIo, doing + ": its metadata size did not settle");
}

// Rank `rank` (0-based, by clip id) of `sharers` clips using one shared row of `total` bytes
// gets floor(total (rank+1) / n) - floor(total rank / n): the shares add up to `total` exactly.
std::int64_t share_of(std::int64_t total, std::int64_t rank, std::int64_t sharers) {
  if (sharers <= 0) return 0;
  return total * (rank + 1) / sharers - total * rank / sharers;
}

// The clip columns read into a ClipRecord, the skeleton's definition size, the variant and the
// clip's shares of its models; the queries below append its rank among the clips sharing its
// skeleton and their number.
std::string record_columns() {
  // The clip's exact shares (share_of) of the models its segments use, from its rank among and
  // the number of the clips using each model.
  const std::string rank =
      "(SELECT COUNT(DISTINCT s3.clip_id) FROM segments s3 WHERE s3.model_id = m.id"
      " AND s3.clip_id < c.id)";
  const std::string users =
      "(SELECT COUNT(DISTINCT s4.clip_id) FROM segments s4 WHERE s4.model_id = m.id)";
  return "c.id, c.name, col.name, c.skeleton_id, s.joint_count, c.source_path, c.source_format, "
         "c.source_hash, c.source_bytes, c.frames, c.frame_time_s, c.channels, c.raw_f32_bytes, "
         "c.units, c.codec, c.error_target_kind, c.error_target, c.max_err, c.mean_err, "
         "c.distortion, c.stored_bytes, c.ingested_at, length(s.definition), c.codec_variant, "
         "(SELECT COALESCE(SUM(length(m.payload) * (" +
         rank + " + 1) / " + users + " - length(m.payload) * " + rank + " / " + users +
         "), 0) FROM models m WHERE m.id IN (SELECT model_id FROM segments WHERE clip_id = c.id)), "
         "c.shell_distance, c.tolerance_cap, c.metric_max_err, c.units_detected";
}

// For one clip: its rank among the skeleton's sharers by two index lookups.
std::string single_clip_query(std::string_view where) {
  return "SELECT " + record_columns() +
         ", (SELECT COUNT(*) FROM clips o WHERE o.skeleton_id = c.skeleton_id AND o.id < c.id)"
         ", (SELECT COUNT(*) FROM clips o WHERE o.skeleton_id = c.skeleton_id)"
         " FROM clips c JOIN collections col ON col.id = c.collection_id"
         " JOIN skeletons s ON s.id = c.skeleton_id WHERE " +
         std::string(where);
}

// For many clips: ranks over all clips in one pass (window functions over the whole table, so
// that filtering by collection does not change the shares).
std::string many_clips_query(std::string_view where) {
  return "SELECT " + record_columns() +
         ", r.sharer_rank, r.sharers FROM clips c"
         " JOIN (SELECT id, ROW_NUMBER() OVER (PARTITION BY skeleton_id ORDER BY id) - 1"
         " AS sharer_rank, COUNT(*) OVER (PARTITION BY skeleton_id) AS sharers FROM clips) r"
         " ON r.id = c.id"
         " JOIN collections col ON col.id = c.collection_id"
         " JOIN skeletons s ON s.id = c.skeleton_id" +
         (where.empty() ? std::string() : " WHERE " + std::string(where)) +
         " ORDER BY col.name, c.name";
}

ClipRecord read_record(const Statement& q) {
  ClipRecord r;
  r.id = q.column_int64(0);
  r.name = q.column_text(1);
  r.collection = q.column_text(2);
  r.skeleton_id = q.column_int64(3);
  r.joints = static_cast<int>(q.column_int64(4));
  r.source_path = q.column_text(5);
  r.source_format = q.column_text(6);
  r.source_hash = q.column_text(7);
  r.source_bytes = q.column_int64(8);
  r.frames = q.column_int64(9);
  r.frame_time_s = q.column_double(10);
  r.channels = static_cast<int>(q.column_int64(11));
  r.raw_f32_bytes = q.column_int64(12);
  r.units = q.column_text(13);
  r.codec = q.column_text(14);
  r.error_target_kind = q.column_text(15);
  r.error_target = q.column_double(16);
  r.max_err = q.column_double(17);
  r.mean_err = q.column_double(18);
  r.distortion = q.column_double(19);
  r.stored_bytes = q.column_int64(20) +
                   share_of(q.column_int64(22), q.column_int64(29), q.column_int64(30)) +
                   q.column_int64(24);
  r.ingested_at = q.column_text(21);
  r.codec_variant = q.column_text(23);
  r.shell_distance = q.column_double(25);
  r.tolerance_cap = q.column_double(26);
  r.metric_max_err = q.column_double(27);
  r.units_detected = q.column_int64(28) != 0;
  return r;
}

Result<std::vector<ClipRecord>> read_records(Statement& q) {
  std::vector<ClipRecord> records;
  while (true) {
    auto row = q.step();
    if (!row) return row.error();
    if (!*row) break;
    records.push_back(read_record(q));
  }
  return records;
}

Result<std::optional<ClipRecord>> read_optional_record(Statement& q) {
  auto row = q.step();
  if (!row) return row.error();
  if (!*row) return std::optional<ClipRecord>();
  return std::optional<ClipRecord>(read_record(q));
}

Result<std::int64_t> query_int(const Connection& c, std::string_view sql, std::string doing) {
  auto q = Statement::prepare(c, sql, std::move(doing));
  if (!q) return q.error();
  MOCARC_RETURN_IF_ERROR(q->step_row());
  return q->column_int64(0);
}

Result<std::string> query_text(const Connection& c, std::string_view sql, std::string doing) {
  auto q = Statement::prepare(c, sql, std::move(doing));
  if (!q) return q.error();
  MOCARC_RETURN_IF_ERROR(q->step_row());
  return q->column_text(0);
}

Error corrupt(std::string message) { return make_error(ErrorCode::kCorrupt, std::move(message)); }

// The newest schema version, after checking that migrations are numbered upwards (1, 2, 3 ...;
// a gap is allowed, for migrations written on branches that land in another order).
int newest_schema_version() {
  const auto& all = migrations();
  int previous = 0;
  for (const Migration& m : all) {
    // Broken numbering is a build defect (schema/ file names), not a runtime condition.
    if (m.version <= previous) return -1;
    previous = m.version;
  }
  return previous;
}

bool table_exists(const Connection& c, std::string_view table, const std::string& doing,
                  Status& status) {
  auto q = Statement::prepare(
      c, "SELECT COUNT(*) FROM sqlite_master WHERE type = 'table' AND name = ?1", doing);
  if (!q) {
    status = q.error();
    return false;
  }
  q->bind(1, std::string(table));
  if (Status st = q->step_row(); !st) {
    status = st;
    return false;
  }
  return q->column_int64(0) > 0;
}

// The migrations this archive has had: the rows of schema_migrations where the table exists;
// before it did, migrations were applied in order, so every one up to user_version.
Result<std::set<int>> applied_migrations(const Connection& c, std::int64_t user_version,
                                         const std::string& doing) {
  std::set<int> applied;
  Status status;
  const bool tracked = table_exists(c, "schema_migrations", doing, status);
  if (!status) return status.error();
  if (!tracked) {
    for (int v = 1; v <= user_version; ++v) applied.insert(v);
    return applied;
  }
  auto q = Statement::prepare(c, "SELECT version FROM schema_migrations", doing);
  if (!q) return q.error();
  while (true) {
    auto row = q->step();
    if (!row) return row.error();
    if (!*row) break;
    applied.insert(static_cast<int>(q->column_int64(0)));
  }
  return applied;
}

// Checks that the file is a mocarc archive (or empty), sets the connection's pragmas and applies
// pending migrations. Returns the schema version.
Result<int> prepare_archive(const Connection& c, bool in_memory) {
  sqlite3_busy_timeout(c.db, kBusyTimeoutMs);
  sqlite3_extended_result_codes(c.db, 1);
  // Before the migrations: schema version 4 measures metadata with it.
  MOCARC_RETURN_IF_ERROR(register_record_bytes(c.db));
  const std::string path(c.path);

  // The first read of the file: a file that is not SQLite fails here with SQLITE_NOTADB.
  auto application_id = query_int(c, "PRAGMA application_id", "reading the application id");
  if (!application_id) {
    if (application_id.error().code == ErrorCode::kCorrupt) {
      return corrupt(path + ": not a mocarc archive: the file is not an SQLite database (" +
                     application_id.error().message + ")");
    }
    return application_id.error();
  }
  const auto app_id = static_cast<std::int32_t>(*application_id);
  if (app_id != 0 && app_id != kApplicationId) {
    return corrupt(path + ": not a mocarc archive: its SQLite application_id is " +
                   hex32(static_cast<std::uint32_t>(app_id)) + ", a mocarc archive has " +
                   hex32(static_cast<std::uint32_t>(kApplicationId)) + " (\"MCAR\")");
  }
  auto user_version = query_int(c, "PRAGMA user_version", "reading the schema version");
  if (!user_version) return user_version.error();
  if (app_id == 0) {
    // application_id is set in the transaction that creates the schema, so a database without
    // it that holds anything belongs to another program: do not add tables to it.
    auto objects = query_int(c, "SELECT COUNT(*) FROM sqlite_master", "reading the schema");
    if (!objects) return objects.error();
    if (*objects != 0 || *user_version != 0) {
      return corrupt(path + ": not a mocarc archive: an SQLite database of another program (" +
                     std::to_string(*objects) + " schema objects, no mocarc application_id)");
    }
  }
  const int newest = newest_schema_version();
  if (newest < 1) {
    return make_error(ErrorCode::kIo, path + ": this build's schema migrations are misnumbered");
  }
  if (*user_version > newest) {
    return corrupt(path + ": archive schema version " + std::to_string(*user_version) +
                   " is newer than this build of mocarc reads (up to " + std::to_string(newest) +
                   "); use a newer mocarc");
  }
  if (*user_version < 0) {
    return corrupt(path + ": archive schema version " + std::to_string(*user_version) +
                   " is not valid");
  }

  if (*user_version == 0) {
    // A new archive gets small pages (kNewArchivePageSize): most rows are a few hundred bytes,
    // which left a third of some b-trees unused with larger pages (docs/format.md). It only takes
    // effect before the file's first page is written, so existing archives keep theirs.
    MOCARC_RETURN_IF_ERROR(exec(c, "PRAGMA page_size = " + std::to_string(kNewArchivePageSize),
                                "setting the page size"));
  }
  if (!in_memory) {
    // WAL lets readers run while a writer commits; NORMAL sync is durable at checkpoints and
    // never corrupts the file in WAL mode.
    auto mode = query_text(c, "PRAGMA journal_mode = WAL", "switching to WAL journal mode");
    if (!mode) return mode.error();
    if (*mode != "wal") {
      return make_error(ErrorCode::kIo, path + ": sqlite: journal mode is '" + *mode +
                                            "', not 'wal' (while switching to WAL journal mode)");
    }
  }
  MOCARC_RETURN_IF_ERROR(exec(c, "PRAGMA foreign_keys = ON; PRAGMA synchronous = NORMAL",
                              "setting connection options"));
  auto foreign_keys = query_int(c, "PRAGMA foreign_keys", "checking foreign key support");
  if (!foreign_keys) return foreign_keys.error();
  if (*foreign_keys != 1) {
    return make_error(ErrorCode::kIo, path + ": sqlite: this SQLite does not enforce foreign keys");
  }

  // Migrations are applied by number, each once; schema_migrations records which (a gap in
  // this build's numbers is filled by a later build, whatever user_version says).
  auto applied = applied_migrations(c, *user_version, "reading the applied schema migrations");
  if (!applied) return applied.error();
  for (int v : *applied) {
    const bool known = std::any_of(migrations().begin(), migrations().end(),
                                   [&](const Migration& m) { return m.version == v; });
    if (!known) {
      return corrupt(path + ": archive has schema migration " + std::to_string(v) +
                     ", which this build of mocarc does not know; use a newer mocarc");
    }
  }
  int version = static_cast<int>(*user_version);
  for (const Migration& m : migrations()) {
    if (applied->count(m.version)) continue;
    const std::string doing = "applying schema migration " + std::string(m.file);
    auto tx = Transaction::begin(c, doing);
    if (!tx) return tx.error();
    // Another process may have migrated between our read and our write lock.
    auto current = query_int(c, "PRAGMA user_version", doing);
    if (!current) return current.error();
    auto now_applied = applied_migrations(c, *current, doing);
    if (!now_applied) return now_applied.error();
    if (now_applied->count(m.version)) {
      version = static_cast<int>(*current);
      MOCARC_RETURN_IF_ERROR(tx->commit());
      continue;
    }
    if (*current == 0) {
      MOCARC_RETURN_IF_ERROR(
          exec(c, "PRAGMA application_id = " + std::to_string(kApplicationId), doing));
    }
    MOCARC_RETURN_IF_ERROR(exec(c, m.sql, doing));
    MOCARC_RETURN_IF_ERROR(exec(c,
                                "CREATE TABLE IF NOT EXISTS schema_migrations ("
                                "version INTEGER PRIMARY KEY, file TEXT NOT NULL)",
                                doing));
    for (int v : *now_applied) {
      MOCARC_RETURN_IF_ERROR(
          exec(c,
               "INSERT OR IGNORE INTO schema_migrations(version, file) VALUES (" +
                   std::to_string(v) + ", '')",
               doing));
    }
    auto record = Statement::prepare(
        c, "INSERT INTO schema_migrations(version, file) VALUES (?1, ?2)", doing);
    if (!record) return record.error();
    record->bind(1, static_cast<std::int64_t>(m.version)).bind(2, std::string(m.file));
    MOCARC_RETURN_IF_ERROR(record->run());
    version = std::max(static_cast<int>(*current), m.version);
    MOCARC_RETURN_IF_ERROR(exec(c, "PRAGMA user_version = " + std::to_string(version), doing));
    MOCARC_RETURN_IF_ERROR(tx->commit());
  }
  return version;
}

// Deletes the given skeletons, models and collection where nothing refers to them any more.
Status delete_orphans(const Connection& c, std::set<std::int64_t> skeleton_ids,
                      const std::set<std::int64_t>& model_ids,
                      std::optional<std::int64_t> collection_id) {
  if (!model_ids.empty()) {
    auto model_skeleton = Statement::prepare(c, "SELECT skeleton_id FROM models WHERE id = ?1",
                                             "finding the skeletons of unused models");
    if (!model_skeleton) return model_skeleton.error();
    auto drop_model = Statement::prepare(c,
                                         "DELETE FROM models WHERE id = ?1 AND NOT EXISTS "
                                         "(SELECT 1 FROM segments WHERE model_id = ?1)",
                                         "deleting unused models");
    if (!drop_model) return drop_model.error();
    for (std::int64_t id : model_ids) {
      model_skeleton->reset();
      model_skeleton->bind(1, id);
      auto row = model_skeleton->step();
      if (!row) return row.error();
      if (*row) skeleton_ids.insert(model_skeleton->column_int64(0));
      drop_model->reset();
      drop_model->bind(1, id);
      MOCARC_RETURN_IF_ERROR(drop_model->run());
    }
  }
  if (!skeleton_ids.empty()) {
    auto drop_skeleton =
        Statement::prepare(c,
                           "DELETE FROM skeletons WHERE id = ?1"
                           " AND NOT EXISTS (SELECT 1 FROM clips WHERE skeleton_id = ?1)"
                           " AND NOT EXISTS (SELECT 1 FROM models WHERE skeleton_id = ?1)",
                           "deleting unused skeletons");
    if (!drop_skeleton) return drop_skeleton.error();
    for (std::int64_t id : skeleton_ids) {
      drop_skeleton->reset();
      drop_skeleton->bind(1, id);
      MOCARC_RETURN_IF_ERROR(drop_skeleton->run());
    }
  }
  if (collection_id) {
    auto drop_collection =
        Statement::prepare(c,
                           "DELETE FROM collections WHERE id = ?1"
                           " AND NOT EXISTS (SELECT 1 FROM clips WHERE collection_id = ?1)",
                           "deleting an empty collection");
    if (!drop_collection) return drop_collection.error();
    drop_collection->bind(1, *collection_id);
    MOCARC_RETURN_IF_ERROR(drop_collection->run());
  }
  return Status::success();
}

// A model row selected as (id, content_hash, topology_hash, components, checksum, payload),
// its checksum checked.
Result<StoredModel> read_model_row(const Statement& q, const std::string& where) {
  StoredModel m;
  m.id = q.column_int64(0);
  m.content_hash = q.column_text(1);
  m.topology_hash = q.column_text(2);
  m.components = static_cast<int>(q.column_int64(3));
  const ByteView blob = q.column_blob(5);
  if (checksum64(blob) != from_sql_bits(q.column_int64(4))) {
    return corrupt(where + "model " + std::to_string(m.id) + ": stored checksum mismatch");
  }
  m.payload.assign(blob.begin(), blob.end());
  return m;
}

// The id of a model with this content, stored now if it is new.
Result<std::int64_t> store_model(const Connection& c, const NewModel& m, std::int64_t skeleton_id,
                                 const std::string& label) {
  if (content_hash_hex(m.payload) != m.content_hash) {
    return make_error(ErrorCode::kUsage,
                      label + ": content hash '" + m.content_hash + "' does not match its payload");
  }
  auto framing = check_framing(m.payload, label);
  if (!framing) return framing.error();
  const std::string doing = "storing " + label;
  auto find = Statement::prepare(c, "SELECT id FROM models WHERE content_hash = ?1", doing);
  if (!find) return find.error();
  find->bind(1, m.content_hash);
  auto row = find->step();
  if (!row) return row.error();
  if (*row) return find->column_int64(0);
  auto insert = Statement::prepare(
      c,
      "INSERT INTO models(skeleton_id, kind, format_version, checksum, payload, content_hash,"
      " topology_hash, components) VALUES (?1, 'pga', ?2, ?3, ?4, ?5, ?6, ?7)",
      doing);
  if (!insert) return insert.error();
  insert->bind(1, skeleton_id)
      .bind(2, static_cast<std::int64_t>(framing->format_version))
      .bind(3, to_sql_bits(checksum64(m.payload)))
      .bind_blob(4, m.payload)
      .bind(5, m.content_hash)
      .bind(6, m.topology_hash)
      .bind(7, static_cast<std::int64_t>(m.components));
  MOCARC_RETURN_IF_ERROR(insert->run());
  return static_cast<std::int64_t>(sqlite3_last_insert_rowid(c.db));
}

// The models used by a clip's segments.
Result<std::set<std::int64_t>> models_of_clip(const Connection& c, std::int64_t clip_id) {
  auto q = Statement::prepare(
      c, "SELECT DISTINCT model_id FROM segments WHERE clip_id = ?1 AND model_id IS NOT NULL",
      "finding the models of clip " + std::to_string(clip_id));
  if (!q) return q.error();
  q->bind(1, clip_id);
  std::set<std::int64_t> ids;
  while (true) {
    auto row = q->step();
    if (!row) return row.error();
    if (!*row) break;
    ids.insert(q->column_int64(0));
  }
  return ids;
}

bool all_digits(const std::string& s) {
  if (s.empty() || s.size() > 18) return false;
  for (char ch : s) {
    if (ch < '0' || ch > '9') return false;
  }
  return true;
}

// Checks a stored blob against its checksum column and its framing; problems go to `problems`.
void check_stored_blob(ByteView blob, std::int64_t stored_checksum,
                       std::optional<std::int64_t> stored_version, const std::string& where,
                       std::vector<VerifyProblem>& problems) {
  const std::uint64_t actual = checksum64(blob);
  if (actual != from_sql_bits(stored_checksum)) {
    problems.push_back({where, "stored checksum " + hex64(from_sql_bits(stored_checksum)) +
                                   " does not match the blob's " + hex64(actual)});
  }
  auto framing = check_framing(blob, "framing");
  if (!framing) {
    problems.push_back({where, framing.error().message});
  } else if (stored_version && *stored_version != framing->format_version) {
    problems.push_back({where, "format_version column says " + std::to_string(*stored_version) +
                                   ", the blob says " + std::to_string(framing->format_version)});
  }
}

// A failed scan of a damaged file is a problem to report; any other failure is an error.
Status scan_failed(const Error& error, std::vector<VerifyProblem>& problems) {
  if (error.code != ErrorCode::kCorrupt) return error;
  problems.push_back({"database", error.message});
  return Status::success();
}

// Runs `sql` and calls `on_row` for each row; a scan that stops on a damaged file is a problem
// to report (scan_failed), any other failure an error.
Status scan_rows(const Connection& c, std::string_view sql, std::string_view what,
                 std::vector<VerifyProblem>& problems,
                 const std::function<void(Statement&)>& on_row) {
  auto q = Statement::prepare(c, sql, std::string(what));
  if (!q) return q.error();
  while (true) {
    auto row = q->step();
    if (!row) return scan_failed(row.error(), problems);
    if (!*row) return Status::success();
    on_row(*q);
  }
}

}  // namespace

Result<StoredBlock> read_block_row(const Statement& q, const std::string& where) {
  StoredBlock block;
  block.stream = q.column_text(1);
  block.first_frame = q.column_int64(2);
  block.frame_count = q.column_int64(3);
  const ByteView blob = q.column_blob(5);
  if (checksum64(blob) != from_sql_bits(q.column_int64(4))) {
    return corrupt(where + " block " + std::to_string(q.column_int64(0)) + " (stream '" +
                   block.stream + "', frame " + std::to_string(block.first_frame) +
                   "): stored checksum mismatch");
  }
  block.payload.assign(blob.begin(), blob.end());
  return block;
}

Archive::Archive(sqlite3* db, std::string path) : db_(db), path_(std::move(path)) {}

Archive::~Archive() { sqlite3_close_v2(db_); }

Result<std::unique_ptr<Archive>> Archive::open(const std::string& path, OpenMode mode) {
  const bool in_memory = path == ":memory:" || path.empty();
  if (mode == OpenMode::kMustExist && !in_memory && !std::filesystem::exists(path)) {
    return make_error(ErrorCode::kNotFound, path + ": no such archive (mocarc ingest creates one)");
  }
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(
      path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr);
  // The Archive owns the handle from here on, so that every failure below closes it.
  std::unique_ptr<Archive> archive(new Archive(db, path));
  const Connection c{archive->db_, archive->path_};
  if (rc != SQLITE_OK) return sqlite_error(c, rc, "opening the archive");
  auto version = prepare_archive(c, in_memory);
  if (!version) return version.error();
  archive->schema_version_ = *version;
  return archive;
}

int Archive::schema_version() const { return schema_version_; }

Result<std::optional<ClipRecord>> Archive::find_clip(const std::string& collection,
                                                     const std::string& name) {
  const Connection c{db_, path_};
  auto q = Statement::prepare(c, single_clip_query("col.name = ?1 AND c.name = ?2"),
                              "finding clip " + clip_label(collection, name));
  if (!q) return q.error();
  q->bind(1, collection).bind(2, name);
  return read_optional_record(*q);
}

Result<ClipRecord> Archive::resolve_clip(const std::string& id_or_name) {
  const Connection c{db_, path_};
  // Digits are an id first; a clip may still be named "17", so an unknown id falls back to names.
  if (all_digits(id_or_name)) {
    std::int64_t id = 0;
    std::from_chars(id_or_name.data(), id_or_name.data() + id_or_name.size(), id);
    auto q = Statement::prepare(c, single_clip_query("c.id = ?1"), "finding clip " + id_or_name);
    if (!q) return q.error();
    q->bind(1, id);
    auto found = read_optional_record(*q);
    if (!found) return found.error();
    if (found->has_value()) return std::move(**found);
  }
  auto q = Statement::prepare(c, single_clip_query("c.name = ?1 ORDER BY col.name"),
                              "finding clip " + id_or_name);
  if (!q) return q.error();
  q->bind(1, id_or_name);
  auto records = read_records(*q);
  if (!records) return records.error();
  if (records->empty()) {
    return make_error(ErrorCode::kNotFound, "no clip named or numbered '" + id_or_name + "'");
  }
  if (records->size() > 1) {
    std::string where;
    for (const ClipRecord& r : *records) {
      where += (where.empty() ? "" : ", ") + r.collection + " (id " + std::to_string(r.id) + ")";
    }
    return make_error(ErrorCode::kUsage, "clip name '" + id_or_name +
                                             "' is in several collections: " + where +
                                             "; give the id instead");
  }
  return std::move(records->front());
}

Result<std::vector<ClipRecord>> Archive::list_clips(const std::optional<std::string>& collection) {
  const Connection c{db_, path_};
  if (collection) {
    auto exists = Statement::prepare(c, "SELECT 1 FROM collections WHERE name = ?1",
                                     "finding collection " + *collection);
    if (!exists) return exists.error();
    exists->bind(1, *collection);
    auto row = exists->step();
    if (!row) return row.error();
    if (!*row) return make_error(ErrorCode::kNotFound, "no collection named '" + *collection + "'");
  }
  auto q =
      Statement::prepare(c, many_clips_query(collection ? "col.name = ?1" : ""), "listing clips");
  if (!q) return q.error();
  if (collection) q->bind(1, *collection);
  return read_records(*q);
}

Result<std::int64_t> Archive::insert_clip(const NewClip& clip, bool replace) {
  const Connection c{db_, path_};
  const ClipRecord& r = clip.record;
  const std::string label = clip_label(r.collection, r.name);
  if (r.collection.empty() || r.name.empty()) {
    return make_error(ErrorCode::kUsage,
                      "clip '" + label + "': a clip needs a collection and a name to be stored");
  }
  for (const NewBlock& b : clip.blocks) {
    if (b.stream.empty() || b.first_frame < 0 || b.frame_count < 0) {
      return make_error(ErrorCode::kUsage, label + ": block of stream '" + b.stream +
                                               "' at frame " + std::to_string(b.first_frame) +
                                               " has no stream name or a negative frame range");
    }
  }
  std::int64_t next_frame = 0;
  for (const NewSegment& g : clip.segments) {
    if (g.first_frame != next_frame || g.frame_count <= 0 ||
        g.model >= static_cast<int>(clip.models.size()) || g.model < -1) {
      return make_error(ErrorCode::kUsage,
                        label + ": segment at frame " + std::to_string(g.first_frame) +
                            " does not follow the one before it or names no stored model");
    }
    next_frame += g.frame_count;
  }
  if (!clip.segments.empty() && next_frame != r.frames) {
    return make_error(ErrorCode::kUsage, label + ": segments cover " + std::to_string(next_frame) +
                                             " of " + std::to_string(r.frames) + " frames");
  }
  MOCARC_RETURN_IF_ERROR(clip.skeleton.validate());
  const Bytes definition = clip.skeleton.serialize();
  const std::string skeleton_hash = content_hash_hex(definition);
  auto skeleton_framing = check_framing(definition, label + ": skeleton definition");
  if (!skeleton_framing) return skeleton_framing.error();

  // Header and block payloads; metadata_bytes (the rows' exact size) is added once every row of
  // the clip is in.
  std::int64_t payload_bytes = static_cast<std::int64_t>(clip.header.size());
  for (const NewBlock& b : clip.blocks)
    payload_bytes += static_cast<std::int64_t>(b.payload.size());

  const std::string doing = "inserting clip " + label;
  // Everything below is one transaction: the guard rolls back on any early return, so a failure
  // (or a killed process) never leaves part of a clip.
  auto tx = Transaction::begin(c, doing);
  if (!tx) return tx.error();

  // Collection.
  std::int64_t collection_id = 0;
  {
    auto insert = Statement::prepare(
        c, "INSERT INTO collections(name) VALUES (?1) ON CONFLICT(name) DO NOTHING", doing);
    if (!insert) return insert.error();
    insert->bind(1, r.collection);
    MOCARC_RETURN_IF_ERROR(insert->run());
    auto find = Statement::prepare(c, "SELECT id FROM collections WHERE name = ?1", doing);
    if (!find) return find.error();
    find->bind(1, r.collection);
    MOCARC_RETURN_IF_ERROR(find->step_row());
    collection_id = find->column_int64(0);
  }

  // An existing clip of that name: a conflict, or removed (blocks and segments by cascade).
  std::set<std::int64_t> old_skeletons;
  std::set<std::int64_t> old_models;
  {
    auto existing = Statement::prepare(
        c, "SELECT id, skeleton_id FROM clips WHERE collection_id = ?1 AND name = ?2", doing);
    if (!existing) return existing.error();
    existing->bind(1, collection_id).bind(2, r.name);
    auto row = existing->step();
    if (!row) return row.error();
    if (*row) {
      const std::int64_t old_id = existing->column_int64(0);
      if (!replace) {
        return make_error(ErrorCode::kConflict, "clip '" + label + "' is already archived (id " +
                                                    std::to_string(old_id) +
                                                    "); replace it to store it again");
      }
      old_skeletons.insert(existing->column_int64(1));
      auto models = models_of_clip(c, old_id);
      if (!models) return models.error();
      old_models = std::move(*models);
      auto drop = Statement::prepare(c, "DELETE FROM clips WHERE id = ?1", doing);
      if (!drop) return drop.error();
      drop->bind(1, old_id);
      MOCARC_RETURN_IF_ERROR(drop->run());
    }
  }

  // Skeleton, shared by content.
  std::int64_t skeleton_id = 0;
  {
    auto find = Statement::prepare(c, "SELECT id FROM skeletons WHERE content_hash = ?1", doing);
    if (!find) return find.error();
    find->bind(1, skeleton_hash);
    auto row = find->step();
    if (!row) return row.error();
    if (*row) {
      skeleton_id = find->column_int64(0);
    } else {
      auto insert = Statement::prepare(
          c,
          "INSERT INTO skeletons(content_hash, joint_count, channel_count, format_version,"
          " checksum, definition) VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
          doing);
      if (!insert) return insert.error();
      insert->bind(1, skeleton_hash)
          .bind(2, static_cast<std::int64_t>(clip.skeleton.joint_count()))
          .bind(3, static_cast<std::int64_t>(clip.skeleton.channel_count()))
          .bind(4, static_cast<std::int64_t>(skeleton_framing->format_version))
          .bind(5, to_sql_bits(checksum64(definition)))
          .bind_blob(6, definition);
      MOCARC_RETURN_IF_ERROR(insert->run());
      skeleton_id = sqlite3_last_insert_rowid(db_);
    }
  }

  // Blobs are checked as they are inserted: a bad one rolls back everything before it.
  auto header_framing = check_framing(clip.header, label + ": header");
  if (!header_framing) return header_framing.error();
  std::int64_t clip_id = 0;
  {
    auto insert = Statement::prepare(
        c,
        "INSERT INTO clips(collection_id, name, skeleton_id, source_path, source_format,"
        " source_hash, source_bytes, frames, frame_time_s, channels, raw_f32_bytes, units,"
        " codec, error_target_kind, error_target, max_err, mean_err, distortion, header,"
        " header_format_version, header_checksum, metadata_bytes, stored_bytes, codec_variant,"
        " shell_distance, tolerance_cap, metric_max_err, ingested_at, units_detected)"
        " VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17,"
        " ?18, ?19, ?20, ?21, ?22, ?23, ?24, ?25, ?26, ?27,"
        " strftime('%Y-%m-%dT%H:%M:%SZ', 'now'), ?28)",
        doing);
    if (!insert) return insert.error();
    insert->bind(1, collection_id)
        .bind(2, r.name)
        .bind(3, skeleton_id)
        .bind(4, r.source_path)
        .bind(5, r.source_format)
        .bind(6, r.source_hash)
        .bind(7, r.source_bytes)
        .bind(8, r.frames)
        .bind(9, r.frame_time_s)
        .bind(10, static_cast<std::int64_t>(r.channels))
        .bind(11, r.raw_f32_bytes)
        .bind(12, r.units)
        .bind(13, r.codec)
        .bind(14, r.error_target_kind)
        .bind(15, r.error_target)
        .bind(16, r.max_err)
        .bind(17, r.mean_err)
        .bind(18, r.distortion)
        .bind_blob(19, clip.header)
        .bind(20, static_cast<std::int64_t>(header_framing->format_version))
        .bind(21, to_sql_bits(checksum64(clip.header)))
        .bind(22, std::int64_t{0})
        .bind(23, payload_bytes)
        .bind(24, r.codec_variant)
        .bind(25, r.shell_distance)
        .bind(26, r.tolerance_cap)
        .bind(27, r.metric_max_err)
        .bind(28, std::int64_t{r.units_detected ? 1 : 0});
    MOCARC_RETURN_IF_ERROR(insert->run());
    clip_id = sqlite3_last_insert_rowid(db_);
  }

  // Models, stored once by content; then the segments naming them.
  std::vector<std::int64_t> model_ids;
  for (std::size_t i = 0; i < clip.models.size(); ++i) {
    auto id = store_model(c, clip.models[i], skeleton_id, label + ": model " + std::to_string(i));
    if (!id) return id.error();
    model_ids.push_back(*id);
  }
  std::vector<std::int64_t> segment_ids;
  {
    auto insert = Statement::prepare(
        c,
        "INSERT INTO segments(clip_id, first_frame, frame_count, model_id, variant)"
        " VALUES (?1, ?2, ?3, ?4, ?5)",
        doing);
    if (!insert) return insert.error();
    for (const NewSegment& g : clip.segments) {
      insert->reset();
      insert->bind(1, clip_id).bind(2, g.first_frame).bind(3, g.frame_count).bind(5, g.variant);
      if (g.model >= 0) {
        insert->bind(4, model_ids[g.model]);
      } else {
        insert->bind_null(4);
      }
      MOCARC_RETURN_IF_ERROR(insert->run());
      segment_ids.push_back(sqlite3_last_insert_rowid(db_));
    }
  }
  // The segment holding a frame (segments are consecutive from frame 0).
  auto segment_of = [&](std::int64_t frame) -> std::optional<std::int64_t> {
    for (std::size_t i = clip.segments.size(); i-- > 0;) {
      if (clip.segments[i].first_frame <= frame) return segment_ids[i];
    }
    return std::nullopt;
  };

  {
    auto insert = Statement::prepare(
        c,
        "INSERT INTO blocks(clip_id, segment_id, stream, first_frame, frame_count,"
        " format_version, checksum, payload) VALUES (?1, ?8, ?2, ?3, ?4, ?5, ?6, ?7)",
        doing);
    if (!insert) return insert.error();
    for (std::size_t i = 0; i < clip.blocks.size(); ++i) {
      const NewBlock& b = clip.blocks[i];
      auto framing = check_framing(b.payload, label + ": block " + std::to_string(i) +
                                                  " (stream '" + b.stream + "', frame " +
                                                  std::to_string(b.first_frame) + ")");
      if (!framing) return framing.error();
      insert->reset();
      insert->bind(1, clip_id)
          .bind(2, b.stream)
          .bind(3, b.first_frame)
          .bind(4, b.frame_count)
          .bind(5, static_cast<std::int64_t>(framing->format_version))
          .bind(6, to_sql_bits(checksum64(b.payload)))
          .bind_blob(7, b.payload);
      if (auto segment = segment_of(b.first_frame)) {
        insert->bind(8, *segment);
      } else {
        insert->bind_null(8);
      }
      MOCARC_RETURN_IF_ERROR(insert->run());
    }
  }

  if (clip.search_features) {
    MOCARC_RETURN_IF_ERROR(insert_search_features(c, clip_id, *clip.search_features, label));
  }
  MOCARC_RETURN_IF_ERROR(measure_metadata(c, clip_id, payload_bytes, doing));
  // What the replaced clip alone used (the new clip may share its skeleton: then it stays).
  MOCARC_RETURN_IF_ERROR(delete_orphans(c, old_skeletons, old_models, std::nullopt));
  MOCARC_RETURN_IF_ERROR(tx->commit());
  return clip_id;
}

Result<ClipPayload> Archive::load_clip(std::int64_t clip_id, std::int64_t first,
                                       std::int64_t count) {
  const Connection c{db_, path_};
  if (first < 0 || count < 0) {
    return make_error(ErrorCode::kUsage, "clip " + std::to_string(clip_id) + ": frame range " +
                                             std::to_string(first) + " + " + std::to_string(count) +
                                             " is negative");
  }
  const std::string doing = "loading clip " + std::to_string(clip_id);
  ClipPayload payload;
  std::string where;
  {
    auto q = Statement::prepare(c, single_clip_query("c.id = ?1"), doing);
    if (!q) return q.error();
    q->bind(1, clip_id);
    auto found = read_optional_record(*q);
    if (!found) return found.error();
    if (!found->has_value()) {
      return make_error(ErrorCode::kNotFound, "no clip with id " + std::to_string(clip_id));
    }
    payload.record = std::move(**found);
    where = "clip " + std::to_string(clip_id) + " (" +
            clip_label(payload.record.collection, payload.record.name) + ")";
  }
  {
    auto q = Statement::prepare(
        c,
        "SELECT s.definition, s.checksum, c.header, c.header_checksum FROM clips c"
        " JOIN skeletons s ON s.id = c.skeleton_id WHERE c.id = ?1",
        doing);
    if (!q) return q.error();
    q->bind(1, clip_id);
    MOCARC_RETURN_IF_ERROR(q->step_row());
    const ByteView definition = q->column_blob(0);
    if (checksum64(definition) != from_sql_bits(q->column_int64(1))) {
      return corrupt(where + ": skeleton " + std::to_string(payload.record.skeleton_id) +
                     ": stored checksum mismatch");
    }
    auto skeleton = motion::Skeleton::deserialize(definition);
    if (!skeleton) {
      return make_error(skeleton.error().code, where + ": " + skeleton.error().message);
    }
    payload.skeleton = std::move(*skeleton);
    const ByteView header = q->column_blob(2);
    if (checksum64(header) != from_sql_bits(q->column_int64(3))) {
      return corrupt(where + ": header: stored checksum mismatch");
    }
    payload.header.assign(header.begin(), header.end());
  }
  {
    auto q = Statement::prepare(
        c,
        "SELECT id, content_hash, topology_hash, components, checksum, payload FROM models"
        " WHERE id IN (SELECT model_id FROM segments WHERE clip_id = ?1) ORDER BY id",
        doing);
    if (!q) return q.error();
    q->bind(1, clip_id);
    while (true) {
      auto row = q->step();
      if (!row) return row.error();
      if (!*row) break;
      auto m = read_model_row(*q, where + ": ");
      if (!m) return m.error();
      payload.models.push_back(std::move(*m));
    }
  }
  if (count == 0) return payload;
  auto q = Statement::prepare(
      c,
      "SELECT id, stream, first_frame, frame_count, checksum, payload FROM blocks"
      " WHERE clip_id = ?1 AND first_frame < ?2 AND first_frame + frame_count > ?3"
      " ORDER BY stream, first_frame",
      doing);
  if (!q) return q.error();
  q->bind(1, clip_id).bind(2, saturated_end(first, count)).bind(3, first);
  while (true) {
    auto row = q->step();
    if (!row) return row.error();
    if (!*row) break;
    auto block = read_block_row(*q, where);
    if (!block) return block.error();
    payload.blocks.push_back(std::move(*block));
  }
  return payload;
}

Result<std::vector<SegmentRecord>> Archive::clip_segments(std::int64_t clip_id) {
  const Connection c{db_, path_};
  const std::string doing = "reading the segments of clip " + std::to_string(clip_id);
  auto exists = Statement::prepare(c, "SELECT 1 FROM clips WHERE id = ?1", doing);
  if (!exists) return exists.error();
  exists->bind(1, clip_id);
  auto found = exists->step();
  if (!found) return found.error();
  if (!*found)
    return make_error(ErrorCode::kNotFound, "no clip with id " + std::to_string(clip_id));
  auto q = Statement::prepare(
      c,
      "SELECT s.first_frame, s.frame_count, s.variant, s.model_id, m.content_hash, m.components,"
      " length(m.payload), (SELECT COUNT(DISTINCT o.clip_id) FROM segments o"
      " WHERE o.model_id = s.model_id)"
      " FROM segments s LEFT JOIN models m ON m.id = s.model_id WHERE s.clip_id = ?1"
      " ORDER BY s.first_frame",
      doing);
  if (!q) return q.error();
  q->bind(1, clip_id);
  std::vector<SegmentRecord> out;
  while (true) {
    auto row = q->step();
    if (!row) return row.error();
    if (!*row) break;
    SegmentRecord g;
    g.first_frame = q->column_int64(0);
    g.frame_count = q->column_int64(1);
    g.variant = q->column_text(2);
    if (!q->column_is_null(3)) {
      g.model_id = q->column_int64(3);
      g.model_hash = q->column_text(4);
      g.model_components = static_cast<int>(q->column_int64(5));
      g.model_bytes = q->column_int64(6);
      g.model_clips = q->column_int64(7);
    }
    out.push_back(std::move(g));
  }
  return out;
}

Result<std::vector<StoredModel>> Archive::list_models(std::int64_t limit) {
  const Connection c{db_, path_};
  auto q = Statement::prepare(
      c,
      "SELECT m.id, m.content_hash, m.topology_hash, m.components, m.checksum, m.payload"
      " FROM models m LEFT JOIN (SELECT model_id, COUNT(DISTINCT clip_id) AS users FROM segments"
      " GROUP BY model_id) u ON u.model_id = m.id WHERE m.content_hash <> ''"
      " ORDER BY COALESCE(u.users, 0) DESC, m.id LIMIT ?1",
      "listing models");
  if (!q) return q.error();
  q->bind(1, limit);
  std::vector<StoredModel> out;
  while (true) {
    auto row = q->step();
    if (!row) return row.error();
    if (!*row) break;
    auto m = read_model_row(*q, "");
    if (!m) return m.error();
    out.push_back(std::move(*m));
  }
  return out;
}

Status Archive::remove_clip(std::int64_t clip_id) {
  const Connection c{db_, path_};
  const std::string doing = "removing clip " + std::to_string(clip_id);
  auto tx = Transaction::begin(c, doing);
  if (!tx) return tx.error();
  auto find =
      Statement::prepare(c, "SELECT skeleton_id, collection_id FROM clips WHERE id = ?1", doing);
  if (!find) return find.error();
  find->bind(1, clip_id);
  auto row = find->step();
  if (!row) return row.error();
  if (!*row) return make_error(ErrorCode::kNotFound, "no clip with id " + std::to_string(clip_id));
  const std::int64_t skeleton_id = find->column_int64(0);
  const std::int64_t collection_id = find->column_int64(1);
  auto models = models_of_clip(c, clip_id);
  if (!models) return models.error();
  auto drop = Statement::prepare(c, "DELETE FROM clips WHERE id = ?1", doing);
  if (!drop) return drop.error();
  drop->bind(1, clip_id);
  MOCARC_RETURN_IF_ERROR(drop->run());
  MOCARC_RETURN_IF_ERROR(delete_orphans(c, {skeleton_id}, *models, collection_id));
  return tx->commit();
}

Result<std::vector<VerifyProblem>> Archive::verify_storage() {
  const Connection c{db_, path_};
  std::vector<VerifyProblem> problems;
  MOCARC_RETURN_IF_ERROR(scan_rows(c, "PRAGMA integrity_check", "checking database integrity",
                                   problems, [&](Statement& q) {
                                     const std::string line = q.column_text(0);
                                     if (line != "ok")
                                       problems.push_back({"database", "integrity check: " + line});
                                   }));
  MOCARC_RETURN_IF_ERROR(scan_rows(
      c, "PRAGMA foreign_key_check", "checking foreign keys", problems, [&](Statement& q) {
        problems.push_back({"database", "row " + std::to_string(q.column_int64(1)) + " of table " +
                                            q.column_text(0) + " refers to a missing row of " +
                                            q.column_text(2)});
      }));
  MOCARC_RETURN_IF_ERROR(scan_rows(
      c,
      "SELECT id, content_hash, joint_count, format_version, checksum,"
      " definition FROM skeletons ORDER BY id",
      "verifying skeletons", problems, [&](Statement& q) {
        const std::string where = "skeleton " + std::to_string(q.column_int64(0));
        const ByteView definition = q.column_blob(5);
        check_stored_blob(definition, q.column_int64(4), q.column_int64(3), where, problems);
        if (content_hash_hex(definition) != q.column_text(1)) {
          problems.push_back({where, "content hash does not match the definition"});
        }
        auto skeleton = motion::Skeleton::deserialize(definition);
        if (!skeleton) {
          problems.push_back({where, skeleton.error().message});
        } else if (skeleton->joint_count() != q.column_int64(2)) {
          problems.push_back(
              {where, "joint_count column says " + std::to_string(q.column_int64(2)) +
                          ", the definition has " + std::to_string(skeleton->joint_count())});
        }
      }));
  MOCARC_RETURN_IF_ERROR(scan_rows(
      c,
      "SELECT c.id, col.name, c.name, c.header_format_version, c.header_checksum, c.header"
      " FROM clips c LEFT JOIN collections col ON col.id = c.collection_id ORDER BY c.id",
      "verifying clip headers", problems, [&](Statement& q) {
        const std::string where = "clip " + std::to_string(q.column_int64(0)) + " (" +
                                  clip_label(q.column_text(1), q.column_text(2)) + ") header";
        check_stored_blob(q.column_blob(5), q.column_int64(4), q.column_int64(3), where, problems);
      }));
  MOCARC_RETURN_IF_ERROR(scan_rows(
      c,
      "SELECT b.id, b.clip_id, col.name, c.name, b.stream, b.first_frame, b.format_version,"
      " b.checksum, b.payload FROM blocks b LEFT JOIN clips c ON c.id = b.clip_id"
      " LEFT JOIN collections col ON col.id = c.collection_id ORDER BY b.clip_id, b.id",
      "verifying blocks", problems, [&](Statement& q) {
        const std::string where = "clip " + std::to_string(q.column_int64(1)) + " (" +
                                  clip_label(q.column_text(2), q.column_text(3)) + ") block " +
                                  std::to_string(q.column_int64(0));
        const std::size_t before = problems.size();
        check_stored_blob(q.column_blob(8), q.column_int64(7), q.column_int64(6), where, problems);
        for (std::size_t i = before; i < problems.size(); ++i) {
          problems[i].what = "stream '" + q.column_text(4) + "', frame " +
                             std::to_string(q.column_int64(5)) + ": " + problems[i].what;
        }
      }));
  // The accounting: a clip's metadata_bytes is what its rows measure, and its stored_bytes its
  // header, its blocks' payloads and that (the report adds its shares of shared rows).
  MOCARC_RETURN_IF_ERROR(scan_rows(
      c,
      "SELECT c.id, col.name, c.name, c.metadata_bytes, m.metadata_bytes, c.stored_bytes,"
      " length(c.header) + COALESCE((SELECT SUM(length(b.payload)) FROM blocks b"
      " WHERE b.clip_id = c.id), 0) + m.metadata_bytes"
      " FROM clips c JOIN clip_metadata_bytes m ON m.clip_id = c.id"
      " LEFT JOIN collections col ON col.id = c.collection_id ORDER BY c.id",
      "verifying stored bytes", problems, [&](Statement& q) {
        const std::string where = "clip " + std::to_string(q.column_int64(0)) + " (" +
                                  clip_label(q.column_text(1), q.column_text(2)) + ")";
        if (q.column_int64(3) != q.column_int64(4)) {
          problems.push_back({where, "metadata_bytes says " + std::to_string(q.column_int64(3)) +
                                         ", its rows measure " +
                                         std::to_string(q.column_int64(4))});
        } else if (q.column_int64(5) != q.column_int64(6)) {
          problems.push_back({where, "stored_bytes says " + std::to_string(q.column_int64(5)) +
                                         ", its header, blocks and metadata are " +
                                         std::to_string(q.column_int64(6))});
        }
      }));
  MOCARC_RETURN_IF_ERROR(scan_rows(c,
                                   "SELECT id, format_version, checksum, payload FROM models"
                                   " ORDER BY id",
                                   "verifying models", problems, [&](Statement& q) {
                                     check_stored_blob(
                                         q.column_blob(3), q.column_int64(2), q.column_int64(1),
                                         "model " + std::to_string(q.column_int64(0)), problems);
                                   }));
  MOCARC_RETURN_IF_ERROR(verify_search_features(c, problems));
  return problems;
}

}  // namespace mocarc::store
