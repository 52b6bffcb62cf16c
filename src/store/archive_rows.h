// Private to the store: how the archive's rows are read and written, shared by archive.cpp,
// clip_writer.cpp, archive_query.cpp, archive_report.cpp and archive_verify.cpp.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/bytes.h"
#include "core/error.h"
#include "store/clip_index.h"
#include "store/records.h"
#include "store/sql.h"

namespace mocarc::store {

inline Error corrupt(std::string message) {
  return make_error(ErrorCode::kCorrupt, std::move(message));
}

inline std::string clip_label(const std::string& collection, const std::string& name) {
  return collection + "/" + name;
}

// The end of [first, first + count), saturated, so that "to the end" may be a huge count.
inline std::int64_t saturated_end(std::int64_t first, std::int64_t count) {
  return count > std::numeric_limits<std::int64_t>::max() - first
             ? std::numeric_limits<std::int64_t>::max()
             : first + count;
}

// Content hashes (32 hex digits) are stored as their 16 bytes.
Result<Bytes> hash_bytes(const std::string& hex, const std::string& what);
std::string hash_hex(ByteView bytes);
// Times are stored as Unix seconds and read as ISO 8601 UTC ("2024-05-01T12:00:00Z").
std::string iso_time(std::int64_t unix_seconds);
std::optional<std::int64_t> parse_iso_time(const std::string& text);

// The framing of a stored blob of any kind (core/blob.h), checked with the kind and version the
// blob itself declares.
struct Framing {
  std::uint16_t kind = 0;
  std::uint16_t format_version = 0;
};
Result<Framing> check_framing(ByteView blob, const std::string& what);

// A clip's record columns; `where` filters (aliases: c clips, col collections, s skeletons).
// single: one clip; many: ordered by collection, then name. Shares of shared rows come from the
// ranks stored with the clip (docs/format.md, "Shares"): one lookup each, whatever the archive's
// size.
std::string single_clip_query(const Connection& c, std::string_view where);
std::string many_clips_query(const Connection& c, std::string_view where);
ClipRecord read_record(const Statement& q);
// kNotFound when no collection has that name.
Status check_collection_exists(Connection& c, const std::string& collection);
Result<std::vector<ClipRecord>> read_records(Statement& q);
Result<std::optional<ClipRecord>> read_optional_record(Statement& q);

// The clip's block index and its body's size, or kNotFound.
struct StoredIndex {
  ClipIndex index;
  std::string where;  // "clip 12 (cmu/07_01)"
};
Result<StoredIndex> load_index(Connection& c, std::int64_t clip_id, const std::string& doing);
// The blocks at these positions of the index, read from the body in one pass, in index order.
Result<std::vector<StoredBlock>> read_blocks(Connection& c, std::int64_t clip_id,
                                             const StoredIndex& stored,
                                             const std::vector<std::size_t>& which,
                                             const std::string& doing);

// A model row selected as (id, content_hash, topology_hash, components, payload), its framing
// checked.
Result<StoredModel> read_model_row(const Statement& q, const std::string& where);

}  // namespace mocarc::store
