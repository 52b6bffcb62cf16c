// The archive's open and its read paths for whole clips, segments and models; the helpers of
// archive_rows.h. Writes are in clip_writer.cpp, listings and ranges in archive_query.cpp.
#include "store/archive.h"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <ctime>
#include <limits>

#include "core/blob.h"
#include "core/hash.h"
#include "store/archive_rows.h"
#include "store/postgres_connection.h"
#include "store/schema.h"
#include "store/sqlite_connection.h"

namespace mocarc::store {

// ---- archive_rows.h

Result<Bytes> hash_bytes(const std::string& hex, const std::string& what) {
  auto nibble = [](char ch) {
    if (ch >= '0' && ch <= '9') return ch - '0';
    if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
    return -1;
  };
  Bytes out;
  if (hex.size() == 32) {
    for (std::size_t i = 0; i < hex.size(); i += 2) {
      const int hi = nibble(hex[i]), lo = nibble(hex[i + 1]);
      if (hi < 0 || lo < 0) break;
      out.push_back(static_cast<std::uint8_t>(hi * 16 + lo));
    }
  }
  if (out.size() != 16) {
    return make_error(ErrorCode::kUsage,
                      what + ": '" + hex + "' is not a content hash (32 lowercase hex digits)");
  }
  return out;
}

std::string hash_hex(ByteView bytes) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (std::uint8_t b : bytes) {
    out += digits[b >> 4];
    out += digits[b & 0xf];
  }
  return out;
}

std::string iso_time(std::int64_t unix_seconds) {
  const std::time_t t = static_cast<std::time_t>(unix_seconds);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

std::optional<std::int64_t> parse_iso_time(const std::string& text) {
  std::tm tm{};
  char zone = 0;
  if (std::sscanf(text.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d%c", &tm.tm_year, &tm.tm_mon, &tm.tm_mday,
                  &tm.tm_hour, &tm.tm_min, &tm.tm_sec, &zone) != 7 ||
      zone != 'Z') {
    return std::nullopt;
  }
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  return static_cast<std::int64_t>(timegm(&tm));
}

Result<Framing> check_framing(ByteView blob, const std::string& what) {
  if (blob.size() < kBlobHeaderBytes) {
    return corrupt(what + ": " + std::to_string(blob.size()) +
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

namespace {

// Rank `rank` (0-based, by clip id) of `sharers` clips using one shared row of `total` bytes
// gets floor(total (rank+1) / n) - floor(total rank / n): the shares add up to `total` exactly.
std::int64_t share_of(std::int64_t total, std::int64_t rank, std::int64_t sharers) {
  if (sharers <= 0) return 0;
  return total * (rank + 1) / sharers - total * rank / sharers;
}

std::string record_columns(const Connection& c) {
  // The clip's exact shares (share_of) of the models it uses, from its rank among the clips
  // using each (docs/format.md, "Shares").
  return "c.id, c.name, col.name, c.skeleton_id, s.joint_count, c.source_path, c.source_format, "
         "c.source_hash, c.source_bytes, c.frames, c.frame_time_s, c.channels, c.raw_f32_bytes, "
         "c.units, c.codec, c.error_target_kind, c.error_target, c.max_err, c.mean_err, "
         "c.distortion, length(c.block_index) + length(c.body) + " +
         c.clip_metadata_expression() +
         ", c.ingested_at, length(s.definition), c.codec_variant, "
         "(SELECT COALESCE(SUM(length(m.payload) * (cm.clip_rank + 1) / m.clip_count"
         " - length(m.payload) * cm.clip_rank / m.clip_count), 0)"
         " FROM clip_models cm JOIN models m ON m.id = cm.model_id WHERE cm.clip_id = c.id), "
         "c.shell_distance, c.tolerance_cap, c.metric_max_err, c.units_detected, "
         "c.skeleton_rank, s.clip_count";
}

const char* const kRecordTables =
    " FROM clips c JOIN collections col ON col.id = c.collection_id"
    " JOIN skeletons s ON s.id = c.skeleton_id";

}  // namespace

std::string single_clip_query(const Connection& c, std::string_view where) {
  return "SELECT " + record_columns(c) + kRecordTables + " WHERE " + std::string(where);
}

std::string many_clips_query(const Connection& c, std::string_view where) {
  return "SELECT " + record_columns(c) + kRecordTables +
         (where.empty() ? std::string() : " WHERE " + std::string(where)) +
         " ORDER BY col.name, c.name";
}

Status check_collection_exists(Connection& c, const std::string& collection) {
  auto exists = c.prepare("SELECT COUNT(*) FROM collections WHERE name = ?1",
                          "finding collection " + collection);
  if (!exists) return exists.error();
  exists->bind(1, collection);
  MOCARC_RETURN_IF_ERROR(exists->step_row());
  if (exists->column_int64(0) == 0)
    return make_error(ErrorCode::kNotFound, "no collection named '" + collection + "'");
  return Status::success();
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
  r.source_hash = hash_hex(q.column_blob(7));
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
  r.ingested_at = iso_time(q.column_int64(21));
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

Result<StoredIndex> load_index(Connection& c, std::int64_t clip_id, const std::string& doing) {
  auto q = c.prepare(
      "SELECT col.name, c.name, c.block_index, length(c.body)"
      " FROM clips c JOIN collections col ON col.id = c.collection_id WHERE c.id = ?1",
      doing);
  if (!q) return q.error();
  q->bind(1, clip_id);
  auto row = q->step();
  if (!row) return row.error();
  if (!*row) return make_error(ErrorCode::kNotFound, "no clip with id " + std::to_string(clip_id));
  StoredIndex stored;
  stored.where = "clip " + std::to_string(clip_id) + " (" +
                 clip_label(q->column_text(0), q->column_text(1)) + ")";
  auto index =
      decode_clip_index(q->column_blob(2), q->column_int64(3), c.name() + ": " + stored.where);
  if (!index) return index.error();
  stored.index = std::move(*index);
  return stored;
}

Result<std::vector<StoredBlock>> read_blocks(Connection& c, std::int64_t clip_id,
                                             const StoredIndex& stored,
                                             const std::vector<std::size_t>& which,
                                             const std::string& doing) {
  std::vector<StoredBlock> blocks;
  if (which.empty()) return blocks;
  // One span from the first block's start to the last one's end: the blocks of a range are
  // neighbours in the body (index order), so little else is read.
  std::int64_t begin = std::numeric_limits<std::int64_t>::max(), end = 0;
  for (std::size_t i : which) {
    begin = std::min(begin, stored.index.blocks[i].offset);
    end = std::max(end, stored.index.blocks[i].offset + stored.index.blocks[i].size);
  }
  auto span = c.read_body_span(clip_id, begin, end - begin, doing);
  if (!span) return span.error();
  for (std::size_t i : which) {
    const IndexedBlock& b = stored.index.blocks[i];
    StoredBlock block;
    block.stream = b.stream;
    block.first_frame = b.first_frame;
    block.frame_count = b.frame_count;
    const auto at = static_cast<std::size_t>(b.offset - begin);
    block.payload.assign(span->begin() + static_cast<std::ptrdiff_t>(at),
                         span->begin() + static_cast<std::ptrdiff_t>(at + b.size));
    // Checked here, where the store still knows which block it is, so that messages name it.
    auto framing =
        check_framing(block.payload, c.name() + ": " + stored.where + " block " +
                                         std::to_string(i) + " (stream '" + block.stream +
                                         "', frame " + std::to_string(block.first_frame) + ")");
    if (!framing) return framing.error();
    blocks.push_back(std::move(block));
  }
  return blocks;
}

Result<StoredModel> read_model_row(const Statement& q, const std::string& where) {
  StoredModel m;
  m.id = q.column_int64(0);
  m.content_hash = hash_hex(q.column_blob(1));
  m.topology_hash = hash_hex(q.column_blob(2));
  m.components = static_cast<int>(q.column_int64(3));
  const ByteView blob = q.column_blob(4);
  auto framing = check_framing(blob, where + "model " + std::to_string(m.id));
  if (!framing) return framing.error();
  m.payload.assign(blob.begin(), blob.end());
  return m;
}

// ---- Archive

std::string display_name(const std::string& target) {
  return is_postgres_uri(target) ? redact_uri(target) : target;
}

Archive::Archive(std::unique_ptr<Connection> connection, std::string target)
    : c_(std::move(connection)), target_(std::move(target)) {}

Archive::~Archive() = default;

Result<std::unique_ptr<Archive>> Archive::open(const std::string& target, OpenMode mode) {
  auto connection = is_postgres_uri(target) ? open_postgres(target)
                                            : open_sqlite(target, mode == OpenMode::kMustExist);
  if (!connection) return connection.error();
  std::unique_ptr<Archive> archive(new Archive(std::move(*connection), target));
  auto version = migrate(*archive->c_);
  if (!version) return version.error();
  archive->schema_version_ = *version;
  return archive;
}

int Archive::schema_version() const { return schema_version_; }

Result<std::unique_ptr<Archive>> Archive::reopen() const {
  if (target_ == ":memory:" || target_.empty()) {
    return make_error(ErrorCode::kUsage, "an in-memory archive has no second connection");
  }
  return open(target_, OpenMode::kMustExist);
}
const std::string& Archive::name() const { return c_->name(); }
bool Archive::is_postgres() const { return c_->backend() == Backend::kPostgres; }
Status Archive::reconnect(std::chrono::milliseconds wait) { return c_->reconnect(wait); }

Result<std::optional<ClipRecord>> Archive::find_clip(const std::string& collection,
                                                     const std::string& name) {
  auto q = c_->prepare(single_clip_query(*c_, "col.name = ?1 AND c.name = ?2"),
                       "finding clip " + clip_label(collection, name));
  if (!q) return q.error();
  q->bind(1, collection).bind(2, name);
  return read_optional_record(*q);
}

Result<ClipRecord> Archive::resolve_clip(const std::string& id_or_name) {
  auto id = resolve_clip_id(id_or_name);
  if (!id) return id.error();
  auto q = c_->prepare(single_clip_query(*c_, "c.id = ?1"), "finding clip " + id_or_name);
  if (!q) return q.error();
  q->bind(1, *id);
  auto found = read_optional_record(*q);
  if (!found) return found.error();
  // Removed between the two statements.
  if (!found->has_value()) {
    return make_error(ErrorCode::kNotFound, "no clip named or numbered '" + id_or_name + "'");
  }
  return std::move(**found);
}

Result<std::vector<ClipRecord>> Archive::list_clips(const std::optional<std::string>& collection) {
  if (collection) MOCARC_RETURN_IF_ERROR(check_collection_exists(*c_, *collection));
  auto q = c_->prepare(many_clips_query(*c_, collection ? "col.name = ?1" : ""), "listing clips");
  if (!q) return q.error();
  if (collection) q->bind(1, *collection);
  return read_records(*q);
}

Result<ClipPayload> Archive::load_clip(std::int64_t clip_id, std::int64_t first,
                                       std::int64_t count) {
  if (first < 0 || count < 0) {
    return make_error(ErrorCode::kUsage, "clip " + std::to_string(clip_id) + ": frame range " +
                                             std::to_string(first) + " + " + std::to_string(count) +
                                             " is negative");
  }
  const std::string doing = "loading clip " + std::to_string(clip_id);
  // One snapshot for the statements below: a clip replaced meanwhile is read whole, old or new.
  auto read = Transaction::begin_read(*c_, doing);
  if (!read) return read.error();
  ClipPayload payload;
  {
    auto q = c_->prepare(single_clip_query(*c_, "c.id = ?1"), doing);
    if (!q) return q.error();
    q->bind(1, clip_id);
    auto found = read_optional_record(*q);
    if (!found) return found.error();
    if (!found->has_value()) {
      return make_error(ErrorCode::kNotFound, "no clip with id " + std::to_string(clip_id));
    }
    payload.record = std::move(**found);
  }
  auto stored = load_index(*c_, clip_id, doing);
  if (!stored) return stored.error();
  {
    auto q = c_->prepare(
        "SELECT s.definition FROM clips c JOIN skeletons s ON s.id = c.skeleton_id WHERE c.id = ?1",
        doing);
    if (!q) return q.error();
    q->bind(1, clip_id);
    MOCARC_RETURN_IF_ERROR(q->step_row());
    auto skeleton = motion::Skeleton::deserialize(q->column_blob(0));
    if (!skeleton) {
      return make_error(skeleton.error().code, stored->where + ": skeleton " +
                                                   std::to_string(payload.record.skeleton_id) +
                                                   ": " + skeleton.error().message);
    }
    payload.skeleton = std::move(*skeleton);
  }
  auto header = c_->read_body_span(clip_id, 0, stored->index.header_size, doing);
  if (!header) return header.error();
  auto framing = check_framing(*header, c_->name() + ": " + stored->where + ": header");
  if (!framing) return framing.error();
  payload.header = std::move(*header);
  payload.euler_anchor_bytes = stored->index.euler_anchor_bytes;
  {
    auto q = c_->prepare(
        "SELECT id, content_hash, topology_hash, components, payload FROM models"
        " WHERE id IN (SELECT model_id FROM clip_models WHERE clip_id = ?1) ORDER BY id",
        doing);
    if (!q) return q.error();
    q->bind(1, clip_id);
    while (true) {
      auto row = q->step();
      if (!row) return row.error();
      if (!*row) break;
      auto m = read_model_row(*q, stored->where + ": ");
      if (!m) return m.error();
      payload.models.push_back(std::move(*m));
    }
  }
  if (count > 0) {
    auto blocks =
        read_blocks(*c_, clip_id, *stored,
                    blocks_overlapping(stored->index, first, saturated_end(first, count)), doing);
    if (!blocks) return blocks.error();
    payload.blocks = std::move(*blocks);
  }
  return payload;
}

Result<std::vector<SegmentRecord>> Archive::clip_segments(std::int64_t clip_id) {
  const std::string doing = "reading the segments of clip " + std::to_string(clip_id);
  auto read = Transaction::begin_read(*c_, doing);
  if (!read) return read.error();
  auto stored = load_index(*c_, clip_id, doing);
  if (!stored) return stored.error();
  auto q = c_->prepare(
      "SELECT m.content_hash, m.components, length(m.payload),"
      " (SELECT COUNT(*) FROM clip_models o WHERE o.model_id = m.id) FROM models m WHERE m.id = ?1",
      doing);
  if (!q) return q.error();
  std::vector<SegmentRecord> out;
  for (const IndexedSegment& s : stored->index.segments) {
    SegmentRecord g;
    g.first_frame = s.first_frame;
    g.frame_count = s.frame_count;
    g.variant = s.variant;
    if (s.model_id) {
      q->reset();
      q->bind(1, *s.model_id);
      MOCARC_RETURN_IF_ERROR(q->step_row());
      g.model_id = s.model_id;
      g.model_hash = hash_hex(q->column_blob(0));
      g.model_components = static_cast<int>(q->column_int64(1));
      g.model_bytes = q->column_int64(2);
      g.model_clips = q->column_int64(3);
    }
    out.push_back(std::move(g));
  }
  return out;
}

Result<std::vector<StoredModel>> Archive::list_models(std::int64_t limit) {
  auto q = c_->prepare(
      "SELECT m.id, m.content_hash, m.topology_hash, m.components, m.payload"
      " FROM models m LEFT JOIN (SELECT model_id, COUNT(*) AS users FROM clip_models"
      " GROUP BY model_id) u ON u.model_id = m.id"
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

}  // namespace mocarc::store
