// The archive's read paths for queries: filtered clip listings (`mocarc ls`, the server's
// /clips) and block loads for callers that keep a clip's header and skeleton cached.
#include <sqlite3.h>

#include <unordered_set>

#include "store/archive.h"
#include "store/block_rows.h"
#include "store/statement.h"

namespace mocarc::store {

namespace {

Error usage(std::string message) { return make_error(ErrorCode::kUsage, std::move(message)); }

// SQLite's GLOB reads a `[` up to the next `]`, where a `]` right after `[` or `[^` belongs to
// the set; a set that never closes matches nothing, so it is refused instead of listing nothing.
Status check_glob(const std::string& glob) {
  if (glob.empty()) return usage("the name pattern is empty");
  for (std::size_t i = 0; i < glob.size(); ++i) {
    if (glob[i] != '[') continue;
    std::size_t j = i + 1;
    if (j < glob.size() && glob[j] == '^') ++j;
    if (j < glob.size() && glob[j] == ']') ++j;
    while (j < glob.size() && glob[j] != ']') ++j;
    if (j >= glob.size()) {
      return usage("name pattern '" + glob + "': the '[' at character " + std::to_string(i + 1) +
                   " has no closing ']'");
    }
    i = j;
  }
  return Status::success();
}

Status check_not_negative(const std::optional<std::int64_t>& value, const char* what) {
  if (value && *value < 0) {
    return usage(std::string(what) + " " + std::to_string(*value) + " is negative");
  }
  return Status::success();
}

// Ends a read transaction (one snapshot for several statements) however the reading ends.
struct ReadTransaction {
  sqlite3* db;
  ~ReadTransaction() { sqlite3_exec(db, "COMMIT", nullptr, nullptr, nullptr); }
};

}  // namespace

Status ClipQuery::validate() const {
  if (collection && collection->empty()) return usage("the collection name is empty");
  if (name_glob) MOCARC_RETURN_IF_ERROR(check_glob(*name_glob));
  MOCARC_RETURN_IF_ERROR(check_not_negative(skeleton_id, "skeleton id"));
  MOCARC_RETURN_IF_ERROR(check_not_negative(min_frames, "minimum frame count"));
  MOCARC_RETURN_IF_ERROR(check_not_negative(max_frames, "maximum frame count"));
  MOCARC_RETURN_IF_ERROR(check_not_negative(limit, "limit"));
  MOCARC_RETURN_IF_ERROR(check_not_negative(offset, "offset"));
  if (min_frames && max_frames && *min_frames > *max_frames) {
    return usage("minimum frame count " + std::to_string(*min_frames) + " is above the maximum " +
                 std::to_string(*max_frames));
  }
  return Status::success();
}

Result<ClipPage> Archive::query_clips(const ClipQuery& query) {
  MOCARC_RETURN_IF_ERROR(query.validate());
  const Connection c{db_, path_};
  const std::string doing = "listing clips";
  MOCARC_RETURN_IF_ERROR(exec(c, "BEGIN", doing));
  const ReadTransaction end_read{db_};

  // The records come from list_clips, so that a clip reads the same (its share of shared rows
  // included) whichever way it is listed; the filter picks which of them, in the same order.
  auto records = list_clips(query.collection);
  if (!records) return records.error();

  std::string where = " WHERE 1";
  if (query.collection) where += " AND col.name = ?1";
  if (query.name_glob) where += " AND c.name GLOB ?2";
  if (query.skeleton_id) where += " AND c.skeleton_id = ?3";
  if (query.min_frames) where += " AND c.frames >= ?4";
  if (query.max_frames) where += " AND c.frames <= ?5";
  const std::string from = " FROM clips c JOIN collections col ON col.id = c.collection_id" + where;
  auto bind_filter = [&](Statement& q) {
    if (query.collection) q.bind(1, *query.collection);
    if (query.name_glob) q.bind(2, *query.name_glob);
    if (query.skeleton_id) q.bind(3, *query.skeleton_id);
    if (query.min_frames) q.bind(4, *query.min_frames);
    if (query.max_frames) q.bind(5, *query.max_frames);
  };

  ClipPage page;
  {
    auto count = Statement::prepare(c, "SELECT COUNT(*)" + from, doing);
    if (!count) return count.error();
    bind_filter(*count);
    MOCARC_RETURN_IF_ERROR(count->step_row());
    page.total = count->column_int64(0);
  }
  auto ids = Statement::prepare(
      c, "SELECT c.id" + from + " ORDER BY col.name, c.name LIMIT ?6 OFFSET ?7", doing);
  if (!ids) return ids.error();
  bind_filter(*ids);
  ids->bind(6, query.limit ? *query.limit : std::int64_t{-1}).bind(7, query.offset);
  std::unordered_set<std::int64_t> selected;
  while (true) {
    auto row = ids->step();
    if (!row) return row.error();
    if (!*row) break;
    selected.insert(ids->column_int64(0));
  }
  for (ClipRecord& r : *records) {
    if (selected.count(r.id) != 0) page.clips.push_back(std::move(r));
  }
  return page;
}

Result<std::int64_t> Archive::resolve_clip_id(const std::string& id_or_name) {
  const Connection c{db_, path_};
  const std::string doing = "finding clip " + id_or_name;
  // Digits are an id first; a clip may still be named "17", so an unknown id falls back to names.
  const bool digits = !id_or_name.empty() && id_or_name.size() <= 18 &&
                      id_or_name.find_first_not_of("0123456789") == std::string::npos;
  if (digits) {
    auto q = Statement::prepare(c, "SELECT id FROM clips WHERE id = ?1", doing);
    if (!q) return q.error();
    q->bind(1, static_cast<std::int64_t>(std::stoll(id_or_name)));
    auto row = q->step();
    if (!row) return row.error();
    if (*row) return q->column_int64(0);
  }
  auto q = Statement::prepare(c,
                              "SELECT c.id, col.name FROM clips c"
                              " JOIN collections col ON col.id = c.collection_id"
                              " WHERE c.name = ?1 ORDER BY col.name",
                              doing);
  if (!q) return q.error();
  q->bind(1, id_or_name);
  std::vector<std::pair<std::int64_t, std::string>> found;
  while (true) {
    auto row = q->step();
    if (!row) return row.error();
    if (!*row) break;
    found.emplace_back(q->column_int64(0), q->column_text(1));
  }
  if (found.empty()) {
    return make_error(ErrorCode::kNotFound, "no clip named or numbered '" + id_or_name + "'");
  }
  if (found.size() > 1) {
    std::string where;
    for (const auto& [id, collection] : found) {
      where += (where.empty() ? "" : ", ") + collection + " (id " + std::to_string(id) + ")";
    }
    return usage("clip name '" + id_or_name + "' is in several collections: " + where +
                 "; give the id instead");
  }
  return found.front().first;
}

Result<std::vector<StoredBlock>> Archive::load_blocks(std::int64_t clip_id, std::int64_t first,
                                                      std::int64_t count) {
  const Connection c{db_, path_};
  const std::string where = "clip " + std::to_string(clip_id);
  if (first < 0 || count < 0) {
    return usage(where + ": frame range " + std::to_string(first) + " + " + std::to_string(count) +
                 " is negative");
  }
  std::vector<StoredBlock> blocks;
  if (count == 0) return blocks;
  // One statement, so one snapshot: the clip's row and all of its blocks, or nothing.
  auto q = Statement::prepare(
      c,
      "SELECT b.id, b.stream, b.first_frame, b.frame_count, b.checksum, b.payload FROM clips c"
      " LEFT JOIN blocks b ON b.clip_id = c.id AND b.first_frame < ?2"
      " AND b.first_frame + b.frame_count > ?3"
      " WHERE c.id = ?1 ORDER BY b.stream, b.first_frame",
      "loading the blocks of " + where);
  if (!q) return q.error();
  q->bind(1, clip_id).bind(2, saturated_end(first, count)).bind(3, first);
  bool clip_found = false;
  while (true) {
    auto row = q->step();
    if (!row) return row.error();
    if (!*row) break;
    clip_found = true;
    if (q->column_is_null(0)) continue;  // the clip, without a block in the range
    auto block = read_block_row(*q, where);
    if (!block) return block.error();
    blocks.push_back(std::move(*block));
  }
  if (!clip_found)
    return make_error(ErrorCode::kNotFound, "no clip with id " + std::to_string(clip_id));
  return blocks;
}

Result<std::vector<BlockSpan>> Archive::block_spans(std::int64_t clip_id) {
  const Connection c{db_, path_};
  auto q = Statement::prepare(c,
                              "SELECT stream, first_frame, frame_count FROM blocks"
                              " WHERE clip_id = ?1 ORDER BY stream, first_frame",
                              "listing the blocks of clip " + std::to_string(clip_id));
  if (!q) return q.error();
  q->bind(1, clip_id);
  std::vector<BlockSpan> spans;
  while (true) {
    auto row = q->step();
    if (!row) return row.error();
    if (!*row) break;
    spans.push_back(BlockSpan{q->column_text(0), q->column_int64(1), q->column_int64(2)});
  }
  return spans;
}

Result<ModelRecord> Archive::model_record(std::int64_t model_id) {
  const Connection c{db_, path_};
  const std::string doing = "reading model " + std::to_string(model_id);
  MOCARC_RETURN_IF_ERROR(exec(c, "BEGIN", doing));
  const ReadTransaction end_read{db_};
  auto q =
      Statement::prepare(c,
                         "SELECT id, skeleton_id, kind, content_hash, components,"
                         " length(payload), (SELECT COUNT(*) FROM segments WHERE model_id = ?1)"
                         " FROM models WHERE id = ?1",
                         doing);
  if (!q) return q.error();
  q->bind(1, model_id);
  auto row = q->step();
  if (!row) return row.error();
  if (!*row)
    return make_error(ErrorCode::kNotFound, "no model with id " + std::to_string(model_id));
  ModelRecord model;
  model.id = q->column_int64(0);
  model.skeleton_id = q->column_int64(1);
  model.kind = q->column_text(2);
  model.content_hash = q->column_text(3);
  model.components = static_cast<int>(q->column_int64(4));
  model.bytes = q->column_int64(5);
  model.segments = q->column_int64(6);
  auto clips = Statement::prepare(c,
                                  "SELECT c.id, col.name, c.name, COUNT(*) FROM segments s"
                                  " JOIN clips c ON c.id = s.clip_id"
                                  " JOIN collections col ON col.id = c.collection_id"
                                  " WHERE s.model_id = ?1 GROUP BY c.id ORDER BY col.name, c.name",
                                  doing);
  if (!clips) return clips.error();
  clips->bind(1, model_id);
  while (true) {
    auto next = clips->step();
    if (!next) return next.error();
    if (!*next) break;
    model.clips.push_back({clips->column_int64(0), clips->column_text(1), clips->column_text(2),
                           clips->column_int64(3)});
  }
  return model;
}

}  // namespace mocarc::store
