// Archive::report(): where the archive's bytes go, from one read snapshot. Kept apart from
// archive.cpp because it only reads and only aggregates.
//
// The accounting: stored payloads (block payloads by stream, model payloads, clip headers,
// skeleton definitions and the clips' measured metadata: their rows' records less the blobs)
// plus sqlite_overhead_bytes make up db_file_bytes exactly; the overhead is what SQLite itself
// spends (cell headers and pointers, index b-trees, free space in pages, free pages, the WAL
// until a checkpoint). The dbstat virtual table, where this SQLite has it, breaks the file down
// by b-tree. Blocks that hold
// several streams in one blob are split by the caller's splitter (ReportOptions::split_streams).
#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <tuple>
#include <utility>

#include "store/archive.h"
#include "store/statement.h"

namespace mocarc::store {

namespace {

constexpr const char* kDoing = "reading the storage report";

// Runs `sql` and calls `on_row` for each row.
template <typename OnRow>
Status for_each_row(const Connection& c, std::string_view sql, OnRow&& on_row,
                    std::int64_t bound = -1) {
  auto q = Statement::prepare(c, sql, kDoing);
  if (!q) return q.error();
  if (bound >= 0) q->bind(1, bound);
  while (true) {
    auto row = q->step();
    if (!row) return row.error();
    if (!*row) return Status::success();
    on_row(*q);
  }
}

Result<std::int64_t> query_int(const Connection& c, std::string_view sql) {
  auto q = Statement::prepare(c, sql, kDoing);
  if (!q) return q.error();
  MOCARC_RETURN_IF_ERROR(q->step_row());
  return q->column_int64(0);
}

// Nearest rank: the smallest value with at least p of the values at or below it.
double nearest_rank(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0.0;
  const auto rank = static_cast<std::size_t>(std::ceil(p * static_cast<double>(sorted.size())));
  return sorted[std::clamp<std::size_t>(rank, 1, sorted.size()) - 1];
}

// Over the finite values only: d is infinite for a clip without motion (A = E(A)).
Distribution distribution_of(std::vector<double> values) {
  Distribution d;
  values.erase(
      std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }),
      values.end());
  if (values.empty()) return d;
  std::sort(values.begin(), values.end());
  d.count = static_cast<std::int64_t>(values.size());
  d.min = values.front();
  d.median = nearest_rank(values, 0.5);
  d.p90 = nearest_rank(values, 0.9);
  d.max = values.back();
  return d;
}

ModelUsage read_model_usage(const Statement& q) {
  ModelUsage m;
  m.model_id = q.column_int64(0);
  m.skeleton_id = q.column_int64(1);
  m.kind = q.column_text(2);
  m.components = static_cast<int>(q.column_int64(3));
  m.bytes = q.column_int64(4);
  m.segments = q.column_int64(5);
  m.clips = q.column_int64(6);
  return m;
}

// Models with their use; `where` filters the models table (alias m).
std::string model_usage_query(std::string_view where) {
  return std::string(
             "SELECT m.id, m.skeleton_id, m.kind, m.components, length(m.payload),"
             " COUNT(s.id), COUNT(DISTINCT s.clip_id)"
             " FROM models m LEFT JOIN segments s ON s.model_id = m.id") +
         (where.empty() ? std::string() : " WHERE " + std::string(where)) +
         " GROUP BY m.id ORDER BY m.id";
}

Status read_totals(const Connection& c, const std::vector<ClipRecord>& records,
                   StorageReport& report) {
  std::map<std::int64_t, SkeletonUsage> by_skeleton;
  std::map<std::tuple<std::string, double, double, double>, std::int64_t> targets;
  std::vector<double> distortion, max_err, metric_max_err, tolerance_uses, distortion_uses;
  for (const ClipRecord& r : records) {
    report.clips += 1;
    report.frames += r.frames;
    report.duration_s += static_cast<double>(r.frames) * r.frame_time_s;
    report.raw_f32_bytes += r.raw_f32_bytes;
    report.stored_bytes += r.stored_bytes;
    report.source_bytes += r.source_bytes;
    // Records come ordered by collection.
    if (report.collections.empty() || report.collections.back().collection != r.collection) {
      report.collections.push_back(CollectionUsage{r.collection});
    }
    CollectionUsage& usage = report.collections.back();
    usage.clips += 1;
    usage.frames += r.frames;
    usage.raw_f32_bytes += r.raw_f32_bytes;
    usage.stored_bytes += r.stored_bytes;
    usage.source_bytes += r.source_bytes;
    const std::string variant = r.codec + (r.codec_variant.empty() ? "" : " " + r.codec_variant);
    auto v = std::find_if(report.variants.begin(), report.variants.end(),
                          [&](const VariantUsage& u) { return u.variant == variant; });
    if (v == report.variants.end())
      v = report.variants.insert(report.variants.end(), VariantUsage{variant});
    v->clips += 1;
    v->frames += r.frames;
    v->raw_f32_bytes += r.raw_f32_bytes;
    v->stored_bytes += r.stored_bytes;
    SkeletonUsage& s = by_skeleton[r.skeleton_id];
    s.skeleton_id = r.skeleton_id;
    s.joints = r.joints;
    s.clips += 1;
    s.frames += r.frames;
    s.raw_f32_bytes += r.raw_f32_bytes;
    s.stored_bytes += r.stored_bytes;
    targets[{r.error_target_kind, r.error_target, r.shell_distance, r.tolerance_cap}] += 1;
    distortion.push_back(r.distortion);
    max_err.push_back(r.max_err);
    metric_max_err.push_back(r.metric_max_err);
    if (r.error_target > 0.0) {
      if (r.error_target_kind == "distortion") distortion_uses.push_back(distortion_use(r));
      if (r.error_target_kind == "tolerance" || r.tolerance_cap > 0.0)
        tolerance_uses.push_back(tolerance_use(r));
    }
  }
  std::sort(report.variants.begin(), report.variants.end(),
            [](const VariantUsage& a, const VariantUsage& b) { return a.variant < b.variant; });
  MOCARC_RETURN_IF_ERROR(
      for_each_row(c, "SELECT id, length(definition) FROM skeletons", [&](const Statement& q) {
        auto it = by_skeleton.find(q.column_int64(0));
        if (it != by_skeleton.end()) it->second.definition_bytes = q.column_int64(1);
      }));
  for (auto& [id, usage] : by_skeleton) report.skeleton_usage.push_back(std::move(usage));
  for (const auto& [target, clips] : targets) {
    const auto& [kind, value, shell, cap] = target;
    report.errors.targets.push_back({kind, value, shell, cap, clips});
  }
  report.errors.distortion = distribution_of(std::move(distortion));
  report.errors.max_err = distribution_of(std::move(max_err));
  report.errors.metric_max_err = distribution_of(std::move(metric_max_err));
  report.errors.tolerance_use = distribution_of(std::move(tolerance_uses));
  report.errors.distortion_use = distribution_of(std::move(distortion_uses));
  return Status::success();
}

void rank_clips(const std::vector<ClipRecord>& records, std::int64_t top, StorageReport& report) {
  const auto keep = static_cast<std::size_t>(std::max<std::int64_t>(0, top));
  auto first_n = [&](auto better) {
    std::vector<const ClipRecord*> order;
    for (const ClipRecord& r : records) order.push_back(&r);
    const std::size_t n = std::min(keep, order.size());
    std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(n), order.end(),
                      [&](const ClipRecord* a, const ClipRecord* b) {
                        if (better(*a, *b)) return true;
                        if (better(*b, *a)) return false;
                        return a->id < b->id;
                      });
    std::vector<ClipRecord> out;
    for (std::size_t i = 0; i < n; ++i) out.push_back(*order[i]);
    return out;
  };
  report.top_clips = first_n(
      [](const ClipRecord& a, const ClipRecord& b) { return a.stored_bytes > b.stored_bytes; });
  report.worst_clips = first_n(
      [](const ClipRecord& a, const ClipRecord& b) { return target_use(a) > target_use(b); });
}

Status read_payloads(const Connection& c, StorageReport& report) {
  MOCARC_RETURN_IF_ERROR(
      for_each_row(c, "SELECT COUNT(*), COALESCE(SUM(length(definition)), 0) FROM skeletons",
                   [&](const Statement& q) {
                     report.skeletons = q.column_int64(0);
                     report.skeleton_bytes = q.column_int64(1);
                   }));
  MOCARC_RETURN_IF_ERROR(for_each_row(
      c, "SELECT COALESCE(SUM(length(header)), 0), COALESCE(SUM(metadata_bytes), 0) FROM clips",
      [&](const Statement& q) {
        report.header_bytes = q.column_int64(0);
        report.metadata_bytes = q.column_int64(1);
      }));
  MOCARC_RETURN_IF_ERROR(for_each_row(
      c,
      "SELECT stream, COUNT(*), SUM(length(payload)) FROM blocks GROUP BY stream ORDER BY stream",
      [&](const Statement& q) {
        report.streams.push_back(
            StreamUsage{q.column_text(0), q.column_int64(1), q.column_int64(2)});
      }));
  // Search features are a stream kind of their own ("search"), outside the clips' stored bytes:
  // decoding does not need them.
  return for_each_row(
      c,
      "SELECT COUNT(features), COALESCE(SUM(length(features)), 0)"
      " FROM search_features",
      [&](const Statement& q) {
        if (q.column_int64(0) > 0)
          report.streams.push_back(StreamUsage{"search", q.column_int64(0), q.column_int64(1)});
      });
}

Status read_model_sharing(const Connection& c, std::int64_t top, ModelSharing& sharing) {
  std::vector<ModelUsage> models;
  MOCARC_RETURN_IF_ERROR(for_each_row(c, model_usage_query(""), [&](const Statement& q) {
    models.push_back(read_model_usage(q));
  }));
  MOCARC_RETURN_IF_ERROR(
      for_each_row(c, "SELECT COUNT(*), COUNT(model_id) FROM segments", [&](const Statement& q) {
        sharing.segments = q.column_int64(0);
        sharing.segments_with_model = q.column_int64(1);
      }));
  sharing.models = static_cast<std::int64_t>(models.size());
  std::int64_t clip_uses = 0;
  for (const ModelUsage& m : models) {
    sharing.model_bytes += m.bytes;
    clip_uses += m.clips;
    if (m.clips >= 2) sharing.shared_models += 1;
    if (m.clips >= 1) sharing.bytes_saved_estimate += (m.clips - 1) * m.bytes;
  }
  if (!models.empty()) {
    const auto [fewest, most] = std::minmax_element(
        models.begin(), models.end(),
        [](const ModelUsage& a, const ModelUsage& b) { return a.clips < b.clips; });
    sharing.clips_per_model_min = fewest->clips;
    sharing.clips_per_model_max = most->clips;
    sharing.clips_per_model_mean =
        static_cast<double>(clip_uses) / static_cast<double>(models.size());
  }
  std::stable_sort(models.begin(), models.end(), [](const ModelUsage& a, const ModelUsage& b) {
    return a.clips != b.clips ? a.clips > b.clips : a.bytes > b.bytes;
  });
  models.resize(std::min(models.size(), static_cast<std::size_t>(std::max<std::int64_t>(0, top))));
  sharing.most_shared = std::move(models);
  return Status::success();
}

Result<ClipDetail> read_clip_detail(const Connection& c, const std::vector<ClipRecord>& records,
                                    std::int64_t clip_id) {
  auto found = std::find_if(records.begin(), records.end(),
                            [&](const ClipRecord& r) { return r.id == clip_id; });
  if (found == records.end()) {
    return make_error(ErrorCode::kNotFound, "no clip with id " + std::to_string(clip_id));
  }
  ClipDetail detail;
  detail.record = *found;
  MOCARC_RETURN_IF_ERROR(for_each_row(
      c, "SELECT length(header), metadata_bytes, stored_bytes FROM clips WHERE id = ?1",
      [&](const Statement& q) {
        detail.header_bytes = q.column_int64(0);
        detail.metadata_bytes = q.column_int64(1);
        detail.shared_bytes = detail.record.stored_bytes - q.column_int64(2);
      },
      clip_id));
  MOCARC_RETURN_IF_ERROR(for_each_row(
      c,
      "SELECT stream, COUNT(*), SUM(length(payload)) FROM blocks WHERE clip_id = ?1"
      " GROUP BY stream ORDER BY stream",
      [&](const Statement& q) {
        detail.streams.push_back(
            StreamUsage{q.column_text(0), q.column_int64(1), q.column_int64(2)});
      },
      clip_id));
  MOCARC_RETURN_IF_ERROR(for_each_row(
      c,
      "SELECT s.id, s.first_frame, s.frame_count, s.model_id, s.variant, COUNT(b.id),"
      " COALESCE(SUM(length(b.payload)), 0) FROM segments s"
      " LEFT JOIN blocks b ON b.segment_id = s.id WHERE s.clip_id = ?1"
      " GROUP BY s.id ORDER BY s.first_frame, s.id",
      [&](const Statement& q) {
        SegmentUsage s;
        s.segment_id = q.column_int64(0);
        s.first_frame = q.column_int64(1);
        s.frame_count = q.column_int64(2);
        if (!q.column_is_null(3)) s.model_id = q.column_int64(3);
        s.variant = q.column_text(4);
        s.blocks = q.column_int64(5);
        s.block_bytes = q.column_int64(6);
        detail.segments.push_back(std::move(s));
      },
      clip_id));
  MOCARC_RETURN_IF_ERROR(for_each_row(
      c, model_usage_query("m.id IN (SELECT model_id FROM segments WHERE clip_id = ?1)"),
      [&](const Statement& q) { detail.models.push_back(read_model_usage(q)); }, clip_id));
  return detail;
}

// Replaces, in `streams`, each stream that has a splitter by the sections its blocks hold
// (merged with streams of the same name); `clip_id` limits the blocks to one clip's.
Status split_streams(const Connection& c, const std::map<std::string, BlockSplitter>& splitters,
                     std::optional<std::int64_t> clip_id, std::vector<StreamUsage>& streams) {
  for (const auto& [stream_name, split] : splitters) {
    // A structured binding is named again for the lambda: clang before 16 cannot capture one.
    const std::string& name = stream_name;
    auto whole = std::find_if(streams.begin(), streams.end(),
                              [&](const StreamUsage& s) { return s.stream == name; });
    if (whole == streams.end() || !split) continue;
    streams.erase(whole);
    std::map<std::string, StreamUsage> parts;
    auto q = Statement::prepare(c,
                                clip_id ? "SELECT payload FROM blocks WHERE stream = ?1 AND"
                                          " clip_id = ?2"
                                        : "SELECT payload FROM blocks WHERE stream = ?1",
                                kDoing);
    if (!q) return q.error();
    q->bind(1, name);
    if (clip_id) q->bind(2, *clip_id);
    while (true) {
      auto row = q->step();
      if (!row) return row.error();
      if (!*row) break;
      const ByteView blob = q->column_blob(0);
      const auto size = static_cast<std::int64_t>(blob.size());
      auto sections = split(blob);
      std::int64_t sum = 0;
      if (sections) {
        for (const StreamSection& section : *sections) sum += section.bytes;
      }
      // A block that does not split into its exact size is counted whole (verify tells why).
      if (!sections || sum != size) sections = std::vector<StreamSection>{{name, size}};
      for (const StreamSection& section : *sections) {
        StreamUsage& part = parts[section.stream];
        part.stream = section.stream;
        part.blocks += 1;
        part.bytes += section.bytes;
      }
    }
    for (auto& [stream, part] : parts) {
      const std::string& part_name = stream;
      auto same = std::find_if(streams.begin(), streams.end(),
                               [&](const StreamUsage& s) { return s.stream == part_name; });
      if (same == streams.end()) {
        streams.push_back(std::move(part));
      } else {
        same->blocks += part.blocks;
        same->bytes += part.bytes;
      }
    }
  }
  std::sort(streams.begin(), streams.end(),
            [](const StreamUsage& a, const StreamUsage& b) { return a.stream < b.stream; });
  return Status::success();
}

// Page figures always; b-trees where this SQLite has dbstat (SQLITE_ENABLE_DBSTAT_VTAB, which
// Debian's libsqlite3 has): a library without it fails to prepare the query.
Status read_sqlite_usage(const Connection& c, SqliteUsage& usage) {
  auto page_size = query_int(c, "PRAGMA page_size");
  if (!page_size) return page_size.error();
  auto page_count = query_int(c, "PRAGMA page_count");
  if (!page_count) return page_count.error();
  auto freelist = query_int(c, "PRAGMA freelist_count");
  if (!freelist) return freelist.error();
  usage.page_size = *page_size;
  usage.page_count = *page_count;
  usage.freelist_pages = *freelist;

  auto q = Statement::prepare(
      c,
      "SELECT d.name, COALESCE(m.type, 'table'), COUNT(*), SUM(d.pgsize), SUM(d.payload),"
      " SUM(d.unused) FROM dbstat d LEFT JOIN sqlite_master m ON m.name = d.name"
      " GROUP BY d.name ORDER BY SUM(d.pgsize) DESC, d.name",
      kDoing);
  if (!q) return Status::success();  // no dbstat: page figures only
  usage.dbstat = true;
  std::int64_t btree_pages = 0;
  while (true) {
    auto row = q->step();
    if (!row) return row.error();
    if (!*row) break;
    SqliteBtreeUsage b;
    b.name = q->column_text(0);
    b.index = q->column_text(1) == "index";
    b.pages = q->column_int64(2);
    b.bytes = q->column_int64(3);
    b.payload_bytes = q->column_int64(4);
    b.unused_bytes = q->column_int64(5);
    btree_pages += b.pages;
    usage.btrees.push_back(std::move(b));
  }
  usage.other_pages = usage.page_count - usage.freelist_pages - btree_pages;
  return Status::success();
}

}  // namespace

double tolerance_use(const ClipRecord& record) {
  const double tolerance =
      record.error_target_kind == "tolerance" ? record.error_target : record.tolerance_cap;
  return tolerance > 0.0 ? record.metric_max_err / tolerance : 0.0;
}

double distortion_use(const ClipRecord& record) {
  return record.error_target_kind == "distortion" && record.error_target > 0.0
             ? record.distortion / record.error_target
             : 0.0;
}

double target_use(const ClipRecord& record) {
  if (!(record.error_target > 0.0)) return 0.0;
  return std::max(tolerance_use(record), distortion_use(record));
}

Result<StorageReport> Archive::report(const ReportOptions& options) {
  const Connection c{db_, path_};
  StorageReport report;
  // One read transaction, so that the figures come from one snapshot even while a writer commits.
  MOCARC_RETURN_IF_ERROR(exec(c, "BEGIN", kDoing));
  struct EndRead {
    sqlite3* db;
    ~EndRead() { sqlite3_exec(db, "COMMIT", nullptr, nullptr, nullptr); }
  } end_read{db_};

  auto records = list_clips(std::nullopt);
  if (!records) return records.error();
  MOCARC_RETURN_IF_ERROR(read_totals(c, *records, report));
  rank_clips(*records, options.top, report);
  MOCARC_RETURN_IF_ERROR(read_payloads(c, report));
  MOCARC_RETURN_IF_ERROR(split_streams(c, options.split_streams, std::nullopt, report.streams));
  MOCARC_RETURN_IF_ERROR(read_model_sharing(c, options.top, report.model_sharing));
  report.model_bytes = report.model_sharing.model_bytes;
  if (options.clip_id) {
    auto detail = read_clip_detail(c, *records, *options.clip_id);
    if (!detail) return detail.error();
    MOCARC_RETURN_IF_ERROR(
        split_streams(c, options.split_streams, options.clip_id, detail->streams));
    report.clip = std::move(*detail);
  }
  MOCARC_RETURN_IF_ERROR(read_sqlite_usage(c, report.sqlite));

  if (path_ != ":memory:" && !path_.empty()) {
    std::error_code ec;
    const auto main_bytes = std::filesystem::file_size(path_, ec);
    if (!ec) report.sqlite.main_file_bytes = static_cast<std::int64_t>(main_bytes);
    const auto wal_bytes = std::filesystem::file_size(path_ + "-wal", ec);
    if (!ec) report.sqlite.wal_file_bytes = static_cast<std::int64_t>(wal_bytes);
    report.db_file_bytes = report.sqlite.main_file_bytes + report.sqlite.wal_file_bytes;
    std::int64_t payload =
        report.header_bytes + report.skeleton_bytes + report.metadata_bytes + report.model_bytes;
    for (const StreamUsage& s : report.streams) payload += s.bytes;
    report.sqlite_overhead_bytes = report.db_file_bytes - payload;
  }
  return report;
}

}  // namespace mocarc::store
