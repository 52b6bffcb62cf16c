// Archive::report(): where the archive's bytes go, from one read snapshot. Kept apart from
// archive.cpp because it only reads and only aggregates.
//
// The accounting: stored payloads (block payloads by stream, the clips' block indexes, model
// payloads, clip headers, skeleton definitions and the clips' measured metadata: their rows'
// columns less the blobs) plus sqlite_overhead_bytes make up db_file_bytes exactly; the
// overhead is what the database itself spends (cell headers and pointers, index b-trees, free
// space in pages, free pages, the WAL until a checkpoint; PostgreSQL's tuple headers and
// TOAST). The backend breaks its bytes down by b-tree or table (Connection::usage). Blocks that
// hold several streams in one blob are split by the caller's splitter
// (ReportOptions::split_streams).

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <tuple>
#include <utility>

#include "store/archive.h"
#include "store/archive_rows.h"

namespace mocarc::store {

namespace {

constexpr const char* kDoing = "reading the storage report";

// Runs `sql` and calls `on_row` for each row.
template <typename OnRow>
Status for_each_row(Connection& c, std::string_view sql, OnRow&& on_row, std::int64_t bound = -1) {
  auto q = c.prepare(sql, kDoing);
  if (!q) return q.error();
  if (bound >= 0) q->bind(1, bound);
  while (true) {
    auto row = q->step();
    if (!row) return row.error();
    if (!*row) return Status::success();
    on_row(*q);
  }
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
             " COALESCE(SUM(u.segments), 0), COUNT(u.clip_id)"
             " FROM models m LEFT JOIN clip_models u ON u.model_id = m.id") +
         (where.empty() ? std::string() : " WHERE " + std::string(where)) +
         " GROUP BY m.id ORDER BY m.id";
}

Status read_totals(Connection& c, const std::vector<ClipRecord>& records, StorageReport& report) {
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

// Adds one clip's index to the figures by stream; the codec's header and the store's block
// index are the clip's headers.
void add_index(const ClipIndex& index, std::int64_t index_bytes,
               std::map<std::string, StreamUsage>& streams, std::int64_t& header_bytes,
               std::int64_t& all_index_bytes) {
  header_bytes += index.header_size - index.euler_anchor_bytes + index_bytes;
  all_index_bytes += index_bytes;
  if (index.euler_anchor_bytes > 0) {
    StreamUsage& s = streams["euler_anchors"];  // a section of the header
    s.stream = "euler_anchors";
    s.blocks += 1;
    s.bytes += index.euler_anchor_bytes;
  }
  for (const IndexedBlock& b : index.blocks) {
    StreamUsage& s = streams[b.stream];
    s.stream = b.stream;
    s.blocks += 1;
    s.bytes += b.size;
  }
}

// Header and block bytes by stream from the clips' indexes (one clip's, or all).
Status read_streams(Connection& c, std::optional<std::int64_t> clip_id,
                    std::vector<StreamUsage>& streams, std::int64_t& header_bytes,
                    std::int64_t& index_bytes) {
  std::map<std::string, StreamUsage> by_stream;
  Status decoded = Status::success();
  MOCARC_RETURN_IF_ERROR(for_each_row(
      c,
      std::string("SELECT id, block_index, length(body) FROM clips") +
          (clip_id ? " WHERE id = ?1" : ""),
      [&](const Statement& q) {
        auto index = decode_clip_index(q.column_blob(1), q.column_int64(2),
                                       "clip " + std::to_string(q.column_int64(0)));
        if (!index) {
          if (decoded) decoded = index.error();
          return;
        }
        add_index(*index, static_cast<std::int64_t>(q.column_blob(1).size()), by_stream,
                  header_bytes, index_bytes);
      },
      clip_id ? *clip_id : -1));
  MOCARC_RETURN_IF_ERROR(decoded);
  for (auto& [name, usage] : by_stream) streams.push_back(std::move(usage));
  return Status::success();
}

Status read_payloads(Connection& c, StorageReport& report) {
  MOCARC_RETURN_IF_ERROR(
      for_each_row(c, "SELECT COUNT(*), COALESCE(SUM(length(definition)), 0) FROM skeletons",
                   [&](const Statement& q) {
                     report.skeletons = q.column_int64(0);
                     report.skeleton_bytes = q.column_int64(1);
                   }));
  MOCARC_RETURN_IF_ERROR(
      for_each_row(c, "SELECT COALESCE(SUM(" + c.clip_metadata_expression() + "), 0) FROM clips c",
                   [&](const Statement& q) { report.metadata_bytes = q.column_int64(0); }));
  MOCARC_RETURN_IF_ERROR(
      read_streams(c, std::nullopt, report.streams, report.header_bytes, report.index_bytes));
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

Status read_model_sharing(Connection& c, std::int64_t top, ModelSharing& sharing) {
  std::vector<ModelUsage> models;
  MOCARC_RETURN_IF_ERROR(for_each_row(c, model_usage_query(""), [&](const Statement& q) {
    models.push_back(read_model_usage(q));
  }));
  MOCARC_RETURN_IF_ERROR(for_each_row(c, "SELECT block_index FROM clips", [&](const Statement& q) {
    auto index = decode_clip_index(q.column_blob(0), -1, "a clip");
    if (!index) return;  // verify names it
    for (const IndexedSegment& g : index->segments) {
      sharing.segments += 1;
      if (g.model_id) sharing.segments_with_model += 1;
    }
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

Result<ClipDetail> read_clip_detail(Connection& c, const std::vector<ClipRecord>& records,
                                    std::int64_t clip_id) {
  auto found = std::find_if(records.begin(), records.end(),
                            [&](const ClipRecord& r) { return r.id == clip_id; });
  if (found == records.end()) {
    return make_error(ErrorCode::kNotFound, "no clip with id " + std::to_string(clip_id));
  }
  ClipDetail detail;
  detail.record = *found;
  std::int64_t own_bytes = 0;
  MOCARC_RETURN_IF_ERROR(for_each_row(
      c,
      "SELECT " + c.clip_metadata_expression() +
          ", length(c.block_index) + length(c.body) FROM clips c WHERE c.id = ?1",
      [&](const Statement& q) {
        detail.metadata_bytes = q.column_int64(0);
        own_bytes = q.column_int64(0) + q.column_int64(1);
      },
      clip_id));
  detail.shared_bytes = detail.record.stored_bytes - own_bytes;
  MOCARC_RETURN_IF_ERROR(
      read_streams(c, clip_id, detail.streams, detail.header_bytes, detail.index_bytes));
  auto stored = load_index(c, clip_id, kDoing);
  if (!stored) return stored.error();
  for (std::size_t i = 0; i < stored->index.segments.size(); ++i) {
    const IndexedSegment& g = stored->index.segments[i];
    SegmentUsage s;
    s.segment_id = static_cast<std::int64_t>(i) + 1;
    s.first_frame = g.first_frame;
    s.frame_count = g.frame_count;
    s.model_id = g.model_id;
    s.variant = g.variant;
    for (const IndexedBlock& b : stored->index.blocks) {
      if (segment_of(stored->index, b.first_frame) != static_cast<int>(i)) continue;
      s.blocks += 1;
      s.block_bytes += b.size;
    }
    detail.segments.push_back(std::move(s));
  }
  MOCARC_RETURN_IF_ERROR(for_each_row(
      c, model_usage_query("m.id IN (SELECT model_id FROM clip_models WHERE clip_id = ?1)"),
      [&](const Statement& q) { detail.models.push_back(read_model_usage(q)); }, clip_id));
  return detail;
}

// Replaces, in `streams`, each stream that has a splitter by the sections its blocks hold
// (merged with streams of the same name); `clip_id` limits the blocks to one clip's.
Status split_streams(Connection& c, const std::map<std::string, BlockSplitter>& splitters,
                     std::optional<std::int64_t> clip_id, std::vector<StreamUsage>& streams) {
  for (const auto& [stream_name, split] : splitters) {
    // A structured binding is named again for the lambda: clang before 16 cannot capture one.
    const std::string& name = stream_name;
    auto whole = std::find_if(streams.begin(), streams.end(),
                              [&](const StreamUsage& s) { return s.stream == name; });
    if (whole == streams.end() || !split) continue;
    streams.erase(whole);
    std::map<std::string, StreamUsage> parts;
    auto q = c.prepare(
        std::string("SELECT id, block_index, body FROM clips") + (clip_id ? " WHERE id = ?1" : ""),
        kDoing);
    if (!q) return q.error();
    if (clip_id) q->bind(1, *clip_id);
    while (true) {
      auto row = q->step();
      if (!row) return row.error();
      if (!*row) break;
      const ByteView body = q->column_blob(2);
      auto index = decode_clip_index(q->column_blob(1), static_cast<std::int64_t>(body.size()),
                                     "clip " + std::to_string(q->column_int64(0)));
      if (!index) continue;  // counted whole by read_streams' figures; verify names it
      for (const IndexedBlock& b : index->blocks) {
        if (b.stream != name) continue;
        const ByteView blob =
            body.subspan(static_cast<std::size_t>(b.offset), static_cast<std::size_t>(b.size));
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
  Connection& c = *c_;
  StorageReport report;
  // One read transaction, so that the figures come from one snapshot even while a writer commits.
  auto read = Transaction::begin_read(c, kDoing);
  if (!read) return read.error();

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
  auto usage = c.usage();
  if (!usage) return usage.error();
  report.sqlite = std::move(usage->detail);
  report.db_file_bytes = usage->total_bytes;
  if (report.db_file_bytes > 0) {
    std::int64_t payload =
        report.header_bytes + report.skeleton_bytes + report.metadata_bytes + report.model_bytes;
    for (const StreamUsage& s : report.streams) payload += s.bytes;
    report.sqlite_overhead_bytes = report.db_file_bytes - payload;
  }
  return report;
}

}  // namespace mocarc::store
