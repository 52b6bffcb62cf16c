// The search_features table: Archive's members for it and the rows insert_clip and
// verify_storage handle (search_feature_rows.h). The blob's framing carries its version and
// checksum (core/blob.h).
#include <limits>

#include "core/blob.h"
#include "store/archive.h"
#include "store/archive_rows.h"
#include "store/search_feature_rows.h"

namespace mocarc::store {

namespace {

Status check_features(ByteView blob, const std::string& what) {
  auto opened =
      open_blob(blob, BlobKind::kSearchFeatures, std::numeric_limits<std::uint16_t>::max(), what);
  if (!opened) return opened.error();
  return Status::success();
}

}  // namespace

Status insert_search_features(Connection& c, std::int64_t clip_id,
                              const NewSearchFeatures& features, const std::string& where) {
  const std::string doing = "storing the search features of " + where;
  if (!features.features.empty()) {
    MOCARC_RETURN_IF_ERROR(check_features(features.features, where + ": search features"));
  }
  auto insert = c.prepare(
      "INSERT INTO search_features(clip_id, samples, problem, features) VALUES (?1, ?2, ?3, ?4)"
      " ON CONFLICT(clip_id) DO UPDATE SET samples = excluded.samples,"
      " problem = excluded.problem, features = excluded.features",
      doing);
  if (!insert) return insert.error();
  insert->bind(1, clip_id).bind(2, features.samples).bind(3, features.problem);
  if (features.features.empty()) {
    insert->bind_null(4);
  } else {
    insert->bind_blob(4, features.features);
  }
  return insert->run();
}

Status verify_search_features(Connection& c, std::vector<VerifyProblem>& problems) {
  // Presence is the service's check (verify.cpp); a clip without roles has no blob.
  return scan_rows(
      c,
      "SELECT c.id, col.name, c.name, f.features FROM clips c"
      " JOIN collections col ON col.id = c.collection_id"
      " JOIN search_features f ON f.clip_id = c.id WHERE f.features IS NOT NULL ORDER BY c.id",
      "verifying search features", problems, [&](Statement& q) {
        const std::string where = "clip " + std::to_string(q.column_int64(0)) + " (" +
                                  clip_label(q.column_text(1), q.column_text(2)) +
                                  ") search features";
        if (Status st = check_features(q.column_blob(3), "framing"); !st) {
          problems.push_back({where, st.error().message});
        }
      });
}

Status Archive::put_search_features(std::int64_t clip_id, const NewSearchFeatures& features) {
  const std::string where = "clip " + std::to_string(clip_id);
  auto tx = Transaction::begin(*c_, "storing the search features of " + where);
  if (!tx) return tx.error();
  auto exists =
      query_int(*c_, "SELECT COUNT(*) FROM clips WHERE id = " + std::to_string(clip_id), where);
  if (!exists) return exists.error();
  if (*exists == 0) {
    return make_error(ErrorCode::kNotFound, "no clip with id " + std::to_string(clip_id));
  }
  MOCARC_RETURN_IF_ERROR(insert_search_features(*c_, clip_id, features, where));
  return tx->commit();
}

Result<std::vector<StoredSearchFeatures>> Archive::load_search_features(
    const std::optional<std::string>& collection) {
  const std::string doing = "loading search features";
  auto q = c_->prepare(std::string("SELECT c.id, c.skeleton_id, col.name, c.name, c.frames,"
                                   " c.frame_time_s, CASE WHEN f.clip_id IS NULL THEN 0 ELSE 1 END,"
                                   " f.samples, f.problem, f.features"
                                   " FROM clips c JOIN collections col ON col.id = c.collection_id"
                                   " LEFT JOIN search_features f ON f.clip_id = c.id") +
                           (collection ? " WHERE col.name = ?1" : "") + " ORDER BY c.id",
                       doing);
  if (!q) return q.error();
  if (collection) q->bind(1, *collection);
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
      if (!q->column_is_null(9)) {
        const ByteView blob = q->column_blob(9);
        MOCARC_RETURN_IF_ERROR(check_features(blob, "clip " + std::to_string(f.clip_id) + " (" +
                                                        f.collection + "/" + f.name +
                                                        "): search features"));
        f.features.assign(blob.begin(), blob.end());
      }
    }
    out.push_back(std::move(f));
  }
  return out;
}

}  // namespace mocarc::store
