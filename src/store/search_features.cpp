// The search_features table (schema/007_search_features.sql): Archive's members for it and the
// rows insert_clip and verify_storage handle (search_feature_rows.h).
#include <sqlite3.h>

#include <limits>

#include "core/blob.h"
#include "core/hash.h"
#include "store/archive.h"
#include "store/search_feature_rows.h"

namespace mocarc::store {

namespace {

// The blob's format version from its framing (core/blob.h: u16 at byte 4), after open_blob
// checked the framing.
Result<std::int64_t> framed_version(ByteView blob, const std::string& what) {
  auto opened =
      open_blob(blob, BlobKind::kSearchFeatures, std::numeric_limits<std::uint16_t>::max(), what);
  if (!opened) return opened.error();
  return static_cast<std::int64_t>(opened->format_version);
}

}  // namespace

Status insert_search_features(const Connection& c, std::int64_t clip_id,
                              const NewSearchFeatures& features, const std::string& where) {
  const std::string doing = "storing the search features of " + where;
  std::int64_t version = 0;
  if (!features.features.empty()) {
    auto v = framed_version(features.features, where + ": search features");
    if (!v) return v.error();
    version = *v;
  }
  auto insert = Statement::prepare(
      c,
      "INSERT OR REPLACE INTO search_features(clip_id, samples, format_version, checksum,"
      " problem, features) VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
      doing);
  if (!insert) return insert.error();
  insert->bind(1, clip_id)
      .bind(2, features.samples)
      .bind(3, version)
      .bind(4, to_sql_bits(features.features.empty() ? 0 : checksum64(features.features)))
      .bind(5, features.problem);
  if (features.features.empty()) {
    insert->bind_null(6);
  } else {
    insert->bind_blob(6, features.features);
  }
  return insert->run();
}

Status verify_search_features(const Connection& c, std::vector<VerifyProblem>& problems) {
  auto q = Statement::prepare(
      c,
      "SELECT c.id, col.name, c.name, f.clip_id IS NOT NULL, f.format_version, f.checksum,"
      " f.features FROM clips c JOIN collections col ON col.id = c.collection_id"
      " LEFT JOIN search_features f ON f.clip_id = c.id ORDER BY c.id",
      "verifying search features");
  if (!q) return q.error();
  while (true) {
    auto row = q->step();
    if (!row) {
      if (row.error().code != ErrorCode::kCorrupt) return row.error();
      problems.push_back({"database", row.error().message});
      return Status::success();
    }
    if (!*row) break;
    const std::string where = "clip " + std::to_string(q->column_int64(0)) + " (" +
                              q->column_text(1) + "/" + q->column_text(2) + ") search features";
    if (q->column_int64(3) == 0) continue;  // presence is the service's check (verify.cpp)
    if (q->column_is_null(6)) continue;     // a clip without roles: its problem is its content
    const ByteView blob = q->column_blob(6);
    if (checksum64(blob) != from_sql_bits(q->column_int64(5))) {
      problems.push_back({where, "stored checksum does not match the blob"});
      continue;
    }
    auto version = framed_version(blob, "framing");
    if (!version) {
      problems.push_back({where, version.error().message});
    } else if (*version != q->column_int64(4)) {
      problems.push_back({where, "format_version column says " +
                                     std::to_string(q->column_int64(4)) + ", the blob says " +
                                     std::to_string(*version)});
    }
  }
  return Status::success();
}

Status Archive::put_search_features(std::int64_t clip_id, const NewSearchFeatures& features) {
  const Connection c{db_, path_};
  const std::string where = "clip " + std::to_string(clip_id);
  auto tx = Transaction::begin(c, "storing the search features of " + where);
  if (!tx) return tx.error();
  auto exists = Statement::prepare(c, "SELECT COUNT(*) FROM clips WHERE id = ?1", where);
  if (!exists) return exists.error();
  exists->bind(1, clip_id);
  MOCARC_RETURN_IF_ERROR(exists->step_row());
  if (exists->column_int64(0) == 0) {
    return make_error(ErrorCode::kNotFound, "no clip with id " + std::to_string(clip_id));
  }
  exists->reset();
  MOCARC_RETURN_IF_ERROR(insert_search_features(c, clip_id, features, where));
  return tx->commit();
}

Result<std::vector<StoredSearchFeatures>> Archive::load_search_features(
    const std::optional<std::string>& collection) {
  const Connection c{db_, path_};
  const std::string doing = "loading search features";
  auto q =
      Statement::prepare(c,
                         "SELECT c.id, c.skeleton_id, col.name, c.name, c.frames, c.frame_time_s,"
                         " f.clip_id IS NOT NULL, f.samples, f.problem, f.checksum, f.features"
                         " FROM clips c JOIN collections col ON col.id = c.collection_id"
                         " LEFT JOIN search_features f ON f.clip_id = c.id"
                         " WHERE ?1 IS NULL OR col.name = ?1 ORDER BY c.id",
                         doing);
  if (!q) return q.error();
  if (collection) {
    q->bind(1, *collection);
  } else {
    q->bind_null(1);
  }
  std::vector<StoredSearchFeatures> out;
  while (true) {
    auto row = q->step();
    if (!row) return row.error();
    if (!*row) break;
    StoredSearchFeatures f;
    f.clip_id = q->column_int64(0);
    f.skeleton_id = q->column_int64(1);
    f.collection = q->column_text(2);
    f.name = q->column_text(3);
    f.frames = q->column_int64(4);
    f.frame_time_s = q->column_double(5);
    f.present = q->column_int64(6) != 0;
    if (f.present) {
      f.samples = q->column_int64(7);
      f.problem = q->column_text(8);
      if (!q->column_is_null(10)) {
        const ByteView blob = q->column_blob(10);
        if (checksum64(blob) != from_sql_bits(q->column_int64(9))) {
          return make_error(ErrorCode::kCorrupt,
                            "clip " + std::to_string(f.clip_id) + " (" + f.collection + "/" +
                                f.name + "): search features: stored checksum mismatch");
        }
        f.features.assign(blob.begin(), blob.end());
      }
    }
    out.push_back(std::move(f));
  }
  return out;
}

}  // namespace mocarc::store
