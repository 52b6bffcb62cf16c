// The archive: one SQLite file (WAL, foreign keys, schema migrations from schema/*.sql tracked
// with PRAGMA user_version). The only module that talks to SQLite; sqlite3.h stays in .cpp files.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/bytes.h"
#include "core/error.h"
#include "motion/skeleton.h"

struct sqlite3;

namespace mocarc::store {

inline constexpr std::int32_t kApplicationId = 0x4d434152;  // "MCAR"

struct ClipRecord {
  std::int64_t id = 0;
  std::string name;
  std::string collection;
  std::int64_t skeleton_id = 0;
  int joints = 0;
  std::string source_path;
  std::string source_format;  // "bvh" or "asf-amc"
  std::string source_hash;    // XXH3-128 of the source bytes (both files for ASF/AMC)
  std::int64_t source_bytes = 0;
  std::int64_t frames = 0;
  double frame_time_s = 0.0;
  int channels = 0;  // channels per frame in the source
  std::int64_t raw_f32_bytes = 0;
  std::string units;  // "" when not declared
  std::string codec;
  std::string codec_variant;  // what the codec chose ("coefficients k=3"), "" if it has no variants
  std::string error_target_kind;  // "tolerance" or "distortion"
  double error_target = 0.0;
  double max_err = 0.0;
  double mean_err = 0.0;
  double distortion = 0.0;
  std::int64_t stored_bytes = 0;  // header + blocks + this row's share of metadata
  std::string ingested_at;
};

struct NewBlock {
  std::string stream;
  std::int64_t first_frame = 0;
  std::int64_t frame_count = 0;
  Bytes payload;
};

struct NewClip {
  ClipRecord record;  // id, skeleton_id, stored_bytes and ingested_at are filled by the store
  motion::Skeleton skeleton;
  Bytes header;
  std::vector<NewBlock> blocks;
};

struct StoredBlock {
  std::string stream;
  std::int64_t first_frame = 0;
  std::int64_t frame_count = 0;
  Bytes payload;
};

struct ClipPayload {
  ClipRecord record;
  motion::Skeleton skeleton;
  Bytes header;
  std::vector<StoredBlock> blocks;  // overlapping the range; by stream, then first_frame
};

struct StreamUsage {
  std::string stream;
  std::int64_t blocks = 0;
  std::int64_t bytes = 0;
};

struct CollectionUsage {
  std::string collection;
  std::int64_t clips = 0;
  std::int64_t frames = 0;
  std::int64_t raw_f32_bytes = 0;
  std::int64_t stored_bytes = 0;
  std::int64_t source_bytes = 0;
};

// Clips by what their codec chose ("pga coefficients k=0 +residuals", "reference").
struct VariantUsage {
  std::string variant;
  std::int64_t clips = 0;
  std::int64_t frames = 0;
  std::int64_t raw_f32_bytes = 0;
  std::int64_t stored_bytes = 0;
};

struct StorageReport {
  std::int64_t clips = 0;
  std::int64_t frames = 0;
  double duration_s = 0.0;
  std::int64_t raw_f32_bytes = 0;
  std::int64_t stored_bytes = 0;
  std::int64_t source_bytes = 0;
  std::int64_t db_file_bytes = 0;  // main file plus WAL, 0 for :memory:
  std::int64_t skeletons = 0;
  std::int64_t skeleton_bytes = 0;
  std::int64_t header_bytes = 0;
  std::int64_t metadata_bytes = 0;  // clip rows, estimated from their column sizes
  std::vector<StreamUsage> streams;
  std::vector<CollectionUsage> collections;
  std::vector<VariantUsage> variants;
};

struct VerifyProblem {
  std::string where;  // "clip 12 (cmu/07_01) block 3" or "database"
  std::string what;
};

class Archive {
 public:
  // Opens or creates the file (":memory:" for an in-memory archive) and migrates it to the
  // newest schema. A file that is not a mocarc archive, or is newer than this build, is refused.
  // With kMustExist, a file that is not there is a kNotFound error instead of a new archive
  // (for commands that only read or remove).
  enum class OpenMode { kCreate, kMustExist };
  static Result<std::unique_ptr<Archive>> open(const std::string& path,
                                               OpenMode mode = OpenMode::kCreate);
  ~Archive();
  Archive(const Archive&) = delete;
  Archive& operator=(const Archive&) = delete;

  int schema_version() const;

  // The clip of that name in that collection, if any.
  Result<std::optional<ClipRecord>> find_clip(const std::string& collection,
                                              const std::string& name);
  // A clip by id (digits) or by name; a name present in several collections is an error that
  // lists them; "collection/name" is not special (names contain '/').
  Result<ClipRecord> resolve_clip(const std::string& id_or_name);
  Result<std::vector<ClipRecord>> list_clips(const std::optional<std::string>& collection);

  // Stores the clip, its skeleton (deduplicated by content) and its blocks in one transaction.
  // With `replace`, an existing clip of the same collection and name is removed in the same
  // transaction; without it, an existing one is a kConflict error.
  Result<std::int64_t> insert_clip(const NewClip& clip, bool replace);

  // Header, skeleton and the blocks overlapping [first, first + count).
  Result<ClipPayload> load_clip(std::int64_t clip_id, std::int64_t first, std::int64_t count);

  Status remove_clip(std::int64_t clip_id);

  Result<StorageReport> report();

  // PRAGMA integrity_check and foreign_key_check, every blob's framing and stored checksum.
  // Decoding is the service's part: it iterates clips with load_clip.
  Result<std::vector<VerifyProblem>> verify_storage();

 private:
  explicit Archive(sqlite3* db, std::string path);
  sqlite3* db_;
  std::string path_;
  int schema_version_ = 0;
};

}  // namespace mocarc::store
