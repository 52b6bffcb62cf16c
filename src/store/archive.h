// The archive: clips, their skeletons, models and coded blocks, behind one interface over two
// backends: an SQLite file (the embedded default: WAL, foreign keys) or a PostgreSQL database
// (a libpq connection URI), for archives shared by several machines. The logic is written once
// over store/sql.h; what differs between the backends lives in their connection files.
// Layout and schema: docs/format.md.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/error.h"
#include "store/records.h"

namespace mocarc::store {

class Connection;

// A target as messages may show it: a PostgreSQL URI without its password, a path as it is.
std::string display_name(const std::string& target);

class Archive {
 public:
  // Opens or creates an archive and migrates it to the newest schema. `target` is a file path
  // (":memory:" for an in-memory SQLite archive) or a libpq connection URI
  // ("postgresql://user@host/db", "postgres://..."). A file or database that is not a mocarc
  // archive, one newer than this build, or one written by an unreleased layout is refused.
  // With kMustExist, a file that is not there is a kNotFound error instead of a new archive
  // (for commands that only read or remove); a PostgreSQL database is always there.
  enum class OpenMode { kCreate, kMustExist };
  static Result<std::unique_ptr<Archive>> open(const std::string& target,
                                               OpenMode mode = OpenMode::kCreate);
  ~Archive();
  Archive(const Archive&) = delete;
  Archive& operator=(const Archive&) = delete;

  int schema_version() const;
  // Another connection to the same archive (for a second thread).
  Result<std::unique_ptr<Archive>> reopen() const;
  // The archive as messages name it (a URI's password left out).
  const std::string& name() const;
  bool is_postgres() const;
  // After a kConnectionLost error (the PostgreSQL server restarted or went away): connects
  // again, trying for up to `wait` while the server comes back; a kConnectionLost error if it
  // does not. What was in flight was rolled back (or, if the connection went during a commit,
  // may have been committed): the caller runs it again. A no-op on SQLite.
  Status reconnect(std::chrono::milliseconds wait);

  // The clip of that name in that collection, if any.
  Result<std::optional<ClipRecord>> find_clip(const std::string& collection,
                                              const std::string& name);
  // A clip by id (digits) or by name; a name present in several collections is an error that
  // lists them; "collection/name" is not special (names contain '/').
  Result<ClipRecord> resolve_clip(const std::string& id_or_name);
  // Only the id resolve_clip would find, by the same rules (archive_query.cpp): one short
  // query, for callers that have the rest cached (the server).
  Result<std::int64_t> resolve_clip_id(const std::string& id_or_name);
  Result<std::vector<ClipRecord>> list_clips(const std::optional<std::string>& collection);
  // The clips matching `query` (archive_query.cpp), in list_clips order; an unknown
  // collection is a kNotFound error.
  Result<ClipPage> query_clips(const ClipQuery& query);

  // Stores the clip, its skeleton (deduplicated by content) and its blocks in one transaction.
  // With `replace`, an existing clip of the same collection and name is removed in the same
  // transaction; without it, an existing one is a kConflict error.
  Result<std::int64_t> insert_clip(const NewClip& clip, bool replace);

  // Header, skeleton and the blocks overlapping [first, first + count).
  Result<ClipPayload> load_clip(std::int64_t clip_id, std::int64_t first, std::int64_t count);
  // Only the blocks overlapping [first, first + count) (archive_query.cpp), for a caller that
  // holds the clip's header and skeleton already (the server's cache). A clip that is not there
  // (removed since it was looked up) is a kNotFound error.
  Result<std::vector<StoredBlock>> load_blocks(std::int64_t clip_id, std::int64_t first,
                                               std::int64_t count);
  // Where each of the clip's blocks lies, by stream, then first_frame (archive_query.cpp).
  Result<std::vector<BlockSpan>> block_spans(std::int64_t clip_id);

  Status remove_clip(std::int64_t clip_id);

  // Claims for ingest workers that share an archive (clip_writer.cpp): claim_source takes
  // collection/name for `worker` for `lease_s` seconds and is true when the claim is this
  // worker's (none was there, the last one expired, or it was this worker's already); false
  // while another worker holds it. insert_clip drops the clip's claim in its transaction; a
  // worker that fails gives its claim back with release_claim.
  Result<bool> claim_source(const std::string& collection, const std::string& name,
                            const std::string& worker, std::int64_t lease_s);
  Status release_claim(const std::string& collection, const std::string& name,
                       const std::string& worker);

  // The clip's segments in frame order, with their models (kNotFound for an unknown clip).
  Result<std::vector<SegmentRecord>> clip_segments(std::int64_t clip_id);

  // The model with its clips (archive_query.cpp); kNotFound for an id that is not stored.
  Result<ModelRecord> model_record(std::int64_t model_id);

  // Stored models, most used first (by the number of clips using them), at most `limit`: what
  // an ingest offers its encoders for reuse.
  Result<std::vector<StoredModel>> list_models(std::int64_t limit);

  // Every figure from one read snapshot (archive_report.cpp). A clip_id that is not there is a
  // kNotFound error.
  Result<StorageReport> report(const ReportOptions& options = {});

  // Search features (search_features.cpp). put_ replaces the clip's row (kNotFound for an
  // unknown clip); load_ gives every clip (of `collection`, if given), by id, with or without a
  // row, and checks each blob's checksum.
  Status put_search_features(std::int64_t clip_id, const NewSearchFeatures& features);
  Result<std::vector<StoredSearchFeatures>> load_search_features(
      const std::optional<std::string>& collection);
  // Which clips the archive holds, cheaply (ClipSetVersion): what caches of derived data key on.
  Result<ClipSetVersion> clip_set_version();

  // PRAGMA integrity_check and foreign_key_check, every blob's framing and stored checksum.
  // Decoding is the service's part: it iterates clips with load_clip.
  Result<std::vector<VerifyProblem>> verify_storage();

 private:
  Archive(std::unique_ptr<Connection> connection, std::string target);
  std::unique_ptr<Connection> c_;
  std::string target_;  // as opened, password included: never in messages
  int schema_version_ = 0;
};

}  // namespace mocarc::store
