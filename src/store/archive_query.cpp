// The archive's read paths for queries: filtered clip listings (`mocarc ls`, the server's
// /clips) and block loads for callers that keep a clip's header and skeleton cached.
#include <limits>

#include "store/archive.h"
#include "store/archive_rows.h"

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
  const std::string doing = "listing clips";
  auto read = Transaction::begin_read(*c_, doing);
  if (!read) return read.error();

  if (query.collection) MOCARC_RETURN_IF_ERROR(check_collection_exists(*c_, *query.collection));
  std::string where = "TRUE";
  if (query.collection) where += " AND col.name = ?1";
  if (query.name_glob) where += " AND " + c_->glob_condition("c.name", 2);
  if (query.skeleton_id) where += " AND c.skeleton_id = ?3";
  if (query.min_frames) where += " AND c.frames >= ?4";
  if (query.max_frames) where += " AND c.frames <= ?5";
  auto bind_filter = [&](Statement& q) {
    if (query.collection) q.bind(1, *query.collection);
    if (query.name_glob) q.bind(2, c_->glob_parameter(*query.name_glob));
    if (query.skeleton_id) q.bind(3, *query.skeleton_id);
    if (query.min_frames) q.bind(4, *query.min_frames);
    if (query.max_frames) q.bind(5, *query.max_frames);
  };

  ClipPage page;
  {
    auto count = c_->prepare(
        "SELECT COUNT(*) FROM clips c JOIN collections col ON col.id = c.collection_id WHERE " +
            where,
        doing);
    if (!count) return count.error();
    bind_filter(*count);
    MOCARC_RETURN_IF_ERROR(count->step_row());
    page.total = count->column_int64(0);
  }
  // Records read the same whichever way they are listed: their shares come from stored ranks.
  auto q = c_->prepare(many_clips_query(*c_, where) + " LIMIT ?6 OFFSET ?7", doing);
  if (!q) return q.error();
  bind_filter(*q);
  q->bind(6, query.limit ? *query.limit : std::numeric_limits<std::int64_t>::max())
      .bind(7, query.offset);
  auto records = read_records(*q);
  if (!records) return records.error();
  page.clips = std::move(*records);
  return page;
}

Result<std::int64_t> Archive::resolve_clip_id(const std::string& id_or_name) {
  const std::string doing = "finding clip " + id_or_name;
  // Digits are an id first; a clip may still be named "17", so an unknown id falls back to names.
  const bool digits = !id_or_name.empty() && id_or_name.size() <= 18 &&
                      id_or_name.find_first_not_of("0123456789") == std::string::npos;
  if (digits) {
    auto q = c_->prepare("SELECT id FROM clips WHERE id = ?1", doing);
    if (!q) return q.error();
    q->bind(1, static_cast<std::int64_t>(std::stoll(id_or_name)));
    auto row = q->step();
    if (!row) return row.error();
    if (*row) return q->column_int64(0);
  }
  auto q = c_->prepare(
      "SELECT c.id, col.name FROM clips c JOIN collections col ON col.id = c.collection_id"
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
  const std::string where = "clip " + std::to_string(clip_id);
  if (first < 0 || count < 0) {
    return usage(where + ": frame range " + std::to_string(first) + " + " + std::to_string(count) +
                 " is negative");
  }
  const std::string doing = "loading the blocks of " + where;
  // One snapshot: the clip's index and the body it describes.
  auto read = Transaction::begin_read(*c_, doing);
  if (!read) return read.error();
  auto stored = load_index(*c_, clip_id, doing);
  if (!stored) return stored.error();
  if (count == 0) return std::vector<StoredBlock>();
  return read_blocks(*c_, clip_id, *stored,
                     blocks_overlapping(stored->index, first, saturated_end(first, count)), doing);
}

Result<std::vector<BlockSpan>> Archive::block_spans(std::int64_t clip_id) {
  auto stored = load_index(*c_, clip_id, "listing the blocks of clip " + std::to_string(clip_id));
  if (!stored) {
    if (stored.error().code == ErrorCode::kNotFound) return std::vector<BlockSpan>();
    return stored.error();
  }
  std::vector<BlockSpan> spans;
  for (const IndexedBlock& b : stored->index.blocks) {
    spans.push_back(BlockSpan{b.stream, b.first_frame, b.frame_count});
  }
  return spans;
}

Result<ModelRecord> Archive::model_record(std::int64_t model_id) {
  const std::string doing = "reading model " + std::to_string(model_id);
  auto read = Transaction::begin_read(*c_, doing);
  if (!read) return read.error();
  auto q = c_->prepare(
      "SELECT id, skeleton_id, kind, content_hash, components, length(payload),"
      " (SELECT COALESCE(SUM(segments), 0) FROM clip_models WHERE model_id = ?1)"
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
  model.content_hash = hash_hex(q->column_blob(3));
  model.components = static_cast<int>(q->column_int64(4));
  model.bytes = q->column_int64(5);
  model.segments = q->column_int64(6);
  auto clips = c_->prepare(
      "SELECT c.id, col.name, c.name, cm.segments FROM clip_models cm"
      " JOIN clips c ON c.id = cm.clip_id JOIN collections col ON col.id = c.collection_id"
      " WHERE cm.model_id = ?1 ORDER BY col.name, c.name",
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

Result<ClipSetVersion> Archive::clip_set_version() {
  // Every index holds the ids: the smallest one (clips_by_skeleton) serves the scan.
  auto q = c_->prepare("SELECT COUNT(*), COALESCE(MAX(id), 0), COALESCE(SUM(id), 0) FROM clips",
                       "reading which clips the archive holds");
  if (!q) return q.error();
  MOCARC_RETURN_IF_ERROR(q->step_row());
  return ClipSetVersion{q->column_int64(0), q->column_int64(1), q->column_int64(2)};
}

}  // namespace mocarc::store
