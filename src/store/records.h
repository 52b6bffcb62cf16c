// The archive's plain records: what is stored (New*), what is read back (Stored*, *Record) and
// what the storage report and verify say. No behaviour here but validation and shares of use.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/bytes.h"
#include "core/error.h"
#include "motion/skeleton.h"
#include "store/search_features.h"

namespace mocarc::store {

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
  std::string units;            // "" when neither declared nor detected
  bool units_detected = false;  // units found from the skeleton's size, not declared
  std::string codec;
  std::string codec_variant;      // what the codec chose ("k=3 -2 levels"), "" if it has none
  std::string error_target_kind;  // "tolerance" or "distortion"
  double error_target = 0.0;
  double max_err = 0.0;  // joint and End Site positions
  double mean_err = 0.0;
  double distortion = 0.0;
  std::int64_t stored_bytes = 0;  // header + blocks + this row's share of metadata
  std::string ingested_at;
  // The metric the tolerance held: ACL's shell at this distance (source units), 0 for joint
  // positions; a tolerance beside a target distortion (0: none); the error reached on the metric.
  double shell_distance = 0.0;
  double tolerance_cap = 0.0;
  double metric_max_err = 0.0;
};

struct NewBlock {
  std::string stream;
  std::int64_t first_frame = 0;
  std::int64_t frame_count = 0;
  Bytes payload;
};

// A pose model a clip's segments use. Models are stored once, found by content_hash (checked
// against the payload), and kept while a segment names them.
struct NewModel {
  std::string content_hash;   // content_hash_hex(payload)
  std::string topology_hash;  // which skeletons it may serve (codec/pose_model.h)
  int components = 0;
  Bytes payload;  // a framed blob
};

struct NewSegment {
  std::int64_t first_frame = 0;
  std::int64_t frame_count = 0;
  int model = -1;  // index into NewClip::models, or -1
  std::string variant;
};

struct NewClip {
  ClipRecord record;  // id, skeleton_id, stored_bytes and ingested_at are filled by the store
  motion::Skeleton skeleton;
  Bytes header;
  std::int64_t euler_anchor_bytes = 0;  // of the header (codec::EncodedClip)
  std::vector<NewBlock> blocks;
  std::vector<NewModel> models;
  // Consecutive, covering the clip; each block is recorded in the segment holding its first
  // frame. Empty: one segment without a model.
  std::vector<NewSegment> segments;
  // The clip's search features, stored in its transaction (none: the clip gets no row).
  std::optional<NewSearchFeatures> search_features;
};

// A clip's segment as stored, with what its model is.
struct SegmentRecord {
  std::int64_t first_frame = 0;
  std::int64_t frame_count = 0;
  std::string variant;
  std::optional<std::int64_t> model_id;
  std::string model_hash;  // content hash, "" without a model
  int model_components = 0;
  std::int64_t model_bytes = 0;
  std::int64_t model_clips = 0;  // clips with a segment on that model
};

// One clip that names a model, with how many of its segments do.
struct ModelClip {
  std::int64_t clip_id = 0;
  std::string collection;
  std::string name;
  std::int64_t segments = 0;
};

// A stored model and every clip whose segments use it (archive_query.cpp).
struct ModelRecord {
  std::int64_t id = 0;
  std::int64_t skeleton_id = 0;
  std::string kind;
  std::string content_hash;
  int components = 0;
  std::int64_t bytes = 0;        // the payload's
  std::int64_t segments = 0;     // segments naming it, in every clip
  std::vector<ModelClip> clips;  // by collection, then name
};

struct StoredModel {
  std::int64_t id = 0;
  std::string content_hash;
  std::string topology_hash;
  int components = 0;
  Bytes payload;
};

// Where one block lies, without its payload.
struct BlockSpan {
  std::string stream;
  std::int64_t first_frame = 0;
  std::int64_t frame_count = 0;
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
  std::int64_t euler_anchor_bytes = 0;  // of the header (codec::EncodedClip)
  std::vector<StoredModel> models;      // every model the clip's segments use
  std::vector<StoredBlock> blocks;      // overlapping the range; by stream, then first_frame
};

struct StreamUsage {
  std::string stream;
  std::int64_t blocks = 0;  // blocks holding the stream (or a section of it)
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

// Clips by what their codec chose ("pga k=0 +residuals", "reference").
struct VariantUsage {
  std::string variant;
  std::int64_t clips = 0;
  std::int64_t frames = 0;
  std::int64_t raw_f32_bytes = 0;
  std::int64_t stored_bytes = 0;
};

// Clips of one skeleton (definition); `definition_bytes` is counted once, in their stored bytes.
struct SkeletonUsage {
  std::int64_t skeleton_id = 0;
  int joints = 0;
  std::int64_t definition_bytes = 0;
  std::int64_t clips = 0;
  std::int64_t frames = 0;
  std::int64_t raw_f32_bytes = 0;
  std::int64_t stored_bytes = 0;
};

// A pose model and what uses it.
struct ModelUsage {
  std::int64_t model_id = 0;
  std::int64_t skeleton_id = 0;
  std::string kind;
  int components = 0;
  std::int64_t bytes = 0;  // the stored payload
  std::int64_t segments = 0;
  std::int64_t clips = 0;  // distinct clips with a segment on it
};

struct ModelSharing {
  std::int64_t models = 0;
  std::int64_t model_bytes = 0;
  std::int64_t segments = 0;             // every segment row
  std::int64_t segments_with_model = 0;  // those that name a model
  std::int64_t shared_models = 0;        // used by two clips or more
  std::int64_t clips_per_model_min = 0;
  double clips_per_model_mean = 0.0;
  std::int64_t clips_per_model_max = 0;
  // An estimate of what one model per clip would have added: the sum over models of
  // (clips using it - 1) x its payload bytes (a model of one clip's own would differ in size).
  std::int64_t bytes_saved_estimate = 0;
  std::vector<ModelUsage> most_shared;  // by clips, then bytes; at most ReportOptions::top
};

// Nearest-rank order statistics of one figure over clips whose figure is finite (all 0 when
// count is 0).
struct Distribution {
  std::int64_t count = 0;
  double min = 0.0;
  double median = 0.0;
  double p90 = 0.0;
  double max = 0.0;
};

struct ErrorTargetUsage {
  std::string kind;  // "tolerance" or "distortion"
  double value = 0.0;
  double shell_distance = 0.0;  // the tolerance's metric (ClipRecord::shell_distance)
  double tolerance_cap = 0.0;   // a tolerance beside a distortion (0: none)
  std::int64_t clips = 0;
};

struct ErrorSummary {
  std::vector<ErrorTargetUsage> targets;  // by kind, then value
  Distribution distortion;                // achieved d
  Distribution max_err;                   // source units (mixed when clips' units differ)
  Distribution metric_max_err;            // on each clip's own metric, source units
  // tolerance_use() of the clips held to a tolerance (alone or beside a distortion), and
  // d / target of those with a target distortion.
  Distribution tolerance_use;
  Distribution distortion_use;
};

// How much of its error target a clip uses: metric_max_err / tolerance, or d / target
// distortion (1 = exactly at the target), the larger share when it has both; 0 when the target
// is not positive.
double target_use(const ClipRecord& record);
// metric_max_err / the tolerance every frame meets (0 when there is none).
double tolerance_use(const ClipRecord& record);
// d / the target distortion (0 when there is none).
double distortion_use(const ClipRecord& record);

struct SegmentUsage {
  std::int64_t segment_id = 0;
  std::int64_t first_frame = 0;
  std::int64_t frame_count = 0;
  std::optional<std::int64_t> model_id;
  std::string variant;
  std::int64_t blocks = 0;  // blocks that name this segment
  std::int64_t block_bytes = 0;
};

// Where one clip's bytes are.
struct ClipDetail {
  ClipRecord record;
  std::int64_t header_bytes = 0;  // the codec's header and the store's block index
  std::int64_t index_bytes = 0;   // of which the block index
  std::int64_t metadata_bytes = 0;
  std::int64_t shared_bytes = 0;       // stored_bytes minus its own rows: its shares of shared rows
  std::vector<StreamUsage> streams;    // its blocks by stream
  std::vector<SegmentUsage> segments;  // by first frame
  std::vector<ModelUsage> models;      // the models its segments use (figures archive-wide)
};

// One b-tree (table or index) of the file, from SQLite's dbstat virtual table.
struct SqliteBtreeUsage {
  std::string name;
  bool index = false;
  std::int64_t pages = 0;
  std::int64_t bytes = 0;          // pages x page size
  std::int64_t payload_bytes = 0;  // record bytes on its pages (cell headers excluded)
  std::int64_t unused_bytes = 0;   // free space inside its pages
};

struct SqliteUsage {
  std::int64_t page_size = 0;
  std::int64_t page_count = 0;  // of the database as this read sees it
  std::int64_t freelist_pages = 0;
  std::int64_t main_file_bytes = 0;      // 0 for :memory:
  std::int64_t wal_file_bytes = 0;       // pages not yet checkpointed into the main file
  bool dbstat = false;                   // whether this SQLite has the dbstat table
  std::vector<SqliteBtreeUsage> btrees;  // with dbstat, by bytes (largest first)
  std::int64_t other_pages = 0;  // page_count - freelist - b-tree pages (lock-byte, pointer maps)
};

// A named part of a block blob, for blobs that hold several streams (the PGA codec's blocks:
// root, coefficients, residuals ... in one blob).
struct StreamSection {
  std::string stream;
  std::int64_t bytes = 0;
};
// The sections of one block blob; their bytes add up to the blob's size. The store knows no
// codec: the service passes the codec's splitter (service/storage_report.h).
using BlockSplitter = std::function<Result<std::vector<StreamSection>>(ByteView payload)>;

struct ReportOptions {
  std::int64_t top = 10;                // rows of the top and worst clip lists
  std::optional<std::int64_t> clip_id;  // fill StorageReport::clip for this clip
  // Blocks of these streams are read and reported by section instead (a block that does not
  // split, or whose sections do not add up to its size, stays whole under its stream).
  std::map<std::string, BlockSplitter> split_streams;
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
  std::int64_t header_bytes = 0;    // the codec's headers and the store's block indexes
  std::int64_t index_bytes = 0;     // of which the block indexes (store/clip_index.h)
  std::int64_t metadata_bytes = 0;  // the clips' rows as stored, less their blobs
  std::vector<StreamUsage> streams;
  std::vector<CollectionUsage> collections;
  std::vector<VariantUsage> variants;
  // Added for collection-scale accounting (archive_report.cpp).
  std::int64_t model_bytes = 0;  // payloads of the models table
  // db_file_bytes minus streams, headers, skeletons, metadata and models: page slack, cell and
  // index overhead, the other tables' rows, free pages and the WAL. 0 for :memory:.
  std::int64_t sqlite_overhead_bytes = 0;
  std::vector<SkeletonUsage> skeleton_usage;  // by skeleton id
  std::vector<ClipRecord> top_clips;          // by stored bytes, at most ReportOptions::top
  std::vector<ClipRecord> worst_clips;        // by target_use(), at most ReportOptions::top
  ModelSharing model_sharing;
  ErrorSummary errors;
  SqliteUsage sqlite;
  std::optional<ClipDetail> clip;  // with ReportOptions::clip_id
};

// Which clips `mocarc ls` and the server's /clips list; an empty field matches every clip.
// Values are checked by validate() (service/clip_filter.h parses them from text).
struct ClipQuery {
  std::optional<std::string> collection;
  // SQLite GLOB over the clip name, case-sensitive: `*` any run of characters (`/` included),
  // `?` one character, `[abc]`, `[a-z]`, `[^abc]` one of (or none of) a set.
  std::optional<std::string> name_glob;
  std::optional<std::int64_t> skeleton_id;
  std::optional<std::int64_t> min_frames;  // inclusive
  std::optional<std::int64_t> max_frames;  // inclusive
  std::optional<std::int64_t> limit;       // none: every match
  std::int64_t offset = 0;

  Status validate() const;
};

struct ClipPage {
  std::vector<ClipRecord> clips;  // by collection, then name, after offset and limit
  std::int64_t total = 0;         // clips matching before offset and limit
};

struct VerifyProblem {
  std::string where;  // "clip 12 (cmu/07_01) block 3" or "database"
  std::string what;
};

// Which clips an archive holds, in three numbers. Clip ids are never given twice and a clip's
// rows never change once written, so an insert, a removal or a replacement changes them.
struct ClipSetVersion {
  std::int64_t clips = 0;
  std::int64_t max_id = 0;
  std::int64_t id_sum = 0;
  bool operator==(const ClipSetVersion&) const = default;
};

}  // namespace mocarc::store
