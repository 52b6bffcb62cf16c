// mocarc report [--db FILE] [--json] [--csv] [--top N] [--clip CLIP]
//
// A table on a terminal; --json (service/report_json.h, the object the server's /report serves);
// --csv, the long format `section,item,key,value` that docs/usage.md documents, one figure a row.
#include <charconv>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>
#include <variant>

#include "command.h"
#include "service/clip_json.h"
#include "service/report_json.h"
#include "service/storage_report.h"

namespace mocarc::cli {

namespace {

struct ReportArgs {
  std::string db;
  bool json = false;
  bool csv = false;
  std::int64_t top = 10;
  std::string clip;
};

double ratio_of(std::int64_t raw, std::int64_t stored) {
  return stored > 0 ? static_cast<double>(raw) / static_cast<double>(stored) : 0.0;
}

double bytes_per_second(std::int64_t stored, double duration_s) {
  return duration_s > 0 ? static_cast<double>(stored) / duration_s : 0.0;
}

std::string label(const store::ClipRecord& c) { return c.collection + "/" + c.name; }

// Shortest text that reads back as the same double.
std::string number(double v) {
  char text[32];
  const auto end = std::to_chars(text, text + sizeof text, v).ptr;
  return std::string(text, end);
}

std::string fixed(double v, int decimals) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, v);
  return text;
}

// Fixed decimals, or three significant digits for numbers too large for a column.
std::string compact(double v, int decimals) {
  if (std::abs(v) < 1e6) return fixed(v, decimals);
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", v);
  return text;
}

std::string ratio_text(double ratio) { return "1:" + fixed(ratio, 1); }

// "tolerance 0.01", "distortion 5", "distortion 5 + tolerance 0.1" (source units).
std::string target_text(const std::string& kind, double value, double tolerance_cap) {
  return kind + " " + number(value) +
         (tolerance_cap > 0.0 ? " + tolerance " + number(tolerance_cap) : std::string());
}
std::string target_text(const store::ClipRecord& c) {
  return target_text(c.error_target_kind, c.error_target, c.tolerance_cap);
}

// ---- The terminal table ----

// Rows of cells printed in aligned columns: the first column left-aligned, the others right.
class Table {
 public:
  explicit Table(std::vector<std::string> header) { rows_.push_back(std::move(header)); }
  void add(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
  void print(std::ostream& out) const {
    std::vector<std::size_t> width;
    for (const auto& row : rows_) {
      width.resize(std::max(width.size(), row.size()), 0);
      for (std::size_t i = 0; i < row.size(); ++i) width[i] = std::max(width[i], row[i].size());
    }
    for (const auto& row : rows_) {
      std::string line = " ";
      for (std::size_t i = 0; i < row.size(); ++i) {
        const std::string pad(width[i] - row[i].size(), ' ');
        line += "  " + (i == 0 ? row[i] + pad : pad + row[i]);
      }
      while (!line.empty() && line.back() == ' ') line.pop_back();
      out << line << '\n';
    }
  }

 private:
  std::vector<std::vector<std::string>> rows_;
};

std::string integer(std::int64_t v) { return std::to_string(v); }

// "1 clip", "3 clips".
std::string counted(std::int64_t n, const std::string& noun) {
  return std::to_string(n) + " " + noun + (n == 1 ? "" : "s");
}

std::string percent(std::int64_t part, std::int64_t whole) {
  return whole > 0 ? fixed(100.0 * static_cast<double>(part) / static_cast<double>(whole), 1) + "%"
                   : "-";
}

void print_distribution(Table& t, const std::string& name, const store::Distribution& d,
                        int decimals) {
  if (d.count == 0) return;
  t.add({name, integer(d.count), compact(d.min, decimals), compact(d.median, decimals),
         compact(d.p90, decimals), compact(d.max, decimals)});
}

void print_clip_list(std::ostream& out, const std::vector<store::ClipRecord>& clips) {
  Table t({"clip", "id", "frames", "stored", "ratio", "target", "metric", "metric_err", "max_err",
           "d", "target use"});
  for (const auto& c : clips) {
    t.add({label(c), integer(c.id), integer(c.frames), integer(c.stored_bytes),
           ratio_text(ratio_of(c.raw_f32_bytes, c.stored_bytes)), target_text(c),
           service::metric_label(c), fixed(c.metric_max_err, 4), fixed(c.max_err, 4),
           fixed(c.distortion, 2), fixed(store::target_use(c), 3)});
  }
  t.print(out);
}

void print_clip_detail(std::ostream& out, const store::ClipDetail& d) {
  const store::ClipRecord& c = d.record;
  const double duration_s = static_cast<double>(c.frames) * c.frame_time_s;
  out << "\nclip " << c.id << " (" << label(c) << "): " << c.frames << " frames, "
      << fixed(duration_s, 1) << " s, " << c.joints << " joints, skeleton " << c.skeleton_id << ", "
      << c.codec << (c.codec_variant.empty() ? "" : " " + c.codec_variant) << '\n';
  out << "  stored " << c.stored_bytes << " bytes, ratio "
      << ratio_text(ratio_of(c.raw_f32_bytes, c.stored_bytes)) << " (vs source "
      << ratio_text(ratio_of(c.source_bytes, c.stored_bytes)) << "), "
      << fixed(bytes_per_second(c.stored_bytes, duration_s), 0) << " bytes per second\n";
  // Each figure against its own target.
  out << "  target " << target_text(c) << ":";
  if (const std::string metric = service::metric_label(c); !metric.empty()) {
    out << " error on " << metric << " " << fixed(c.metric_max_err, 4) << " (tolerance use "
        << fixed(store::tolerance_use(c), 3) << "),";
  }
  if (c.error_target_kind == "distortion") {
    out << " d " << fixed(c.distortion, 2) << " (target use " << fixed(store::distortion_use(c), 3)
        << "),";
  }
  out << " max_err " << fixed(c.max_err, 4) << ", mean_err " << fixed(c.mean_err, 4);
  if (c.error_target_kind != "distortion") out << ", d " << fixed(c.distortion, 2);
  out << '\n';
  Table parts({"part", "blocks", "bytes", "share"});
  for (const auto& s : d.streams) {
    parts.add({s.stream, integer(s.blocks), integer(s.bytes), percent(s.bytes, c.stored_bytes)});
  }
  parts.add({"header", "", integer(d.header_bytes), percent(d.header_bytes, c.stored_bytes)});
  parts.add({"metadata", "", integer(d.metadata_bytes), percent(d.metadata_bytes, c.stored_bytes)});
  parts.add({"shares of shared rows", "", integer(d.shared_bytes),
             percent(d.shared_bytes, c.stored_bytes)});
  parts.print(out);
  if (!d.segments.empty()) {
    out << "  segments:\n";
    Table t({"segment", "frames", "model", "variant", "blocks", "bytes"});
    for (const auto& s : d.segments) {
      t.add({integer(s.segment_id),
             integer(s.first_frame) + ":" + integer(s.first_frame + s.frame_count),
             s.model_id ? integer(*s.model_id) : "-", s.variant, integer(s.blocks),
             integer(s.block_bytes)});
    }
    t.print(out);
  }
  if (!d.models.empty()) {
    out << "  models:\n";
    Table t({"model", "kind", "components", "bytes", "segments", "clips"});
    for (const auto& m : d.models) {
      t.add({integer(m.model_id), m.kind, integer(m.components), integer(m.bytes),
             integer(m.segments), integer(m.clips)});
    }
    t.print(out);
  }
}

void print_text(const store::StorageReport& r, const std::string& db, std::ostream& out) {
  out << "mocarc report: " << db << '\n';
  out << "  " << counted(r.clips, "clip") << ", " << counted(r.frames, "frame") << ", "
      << fixed(r.duration_s, 1) << " s of motion, "
      << counted(static_cast<std::int64_t>(r.collections.size()), "collection") << ", "
      << counted(r.skeletons, "skeleton") << "\n";
  out << "  raw_f32_bytes " << r.raw_f32_bytes << ", source files " << r.source_bytes << ", stored "
      << r.stored_bytes << ", file " << r.db_file_bytes << " bytes\n";
  // The file first: it is what users pay for; the stored ratio leaves out the database's own.
  if (r.db_file_bytes > 0) {
    out << "  file ratio " << ratio_text(ratio_of(r.raw_f32_bytes, r.db_file_bytes))
        << " (raw_f32 / file), ";
  } else {
    out << "  ";
  }
  out << "ratio " << ratio_text(ratio_of(r.raw_f32_bytes, r.stored_bytes)) << " (vs source "
      << ratio_text(ratio_of(r.source_bytes, r.stored_bytes)) << "), "
      << fixed(bytes_per_second(r.stored_bytes, r.duration_s), 0)
      << " bytes per second of motion\n";

  // Shares of the file when there is one, else of the stored bytes.
  const std::int64_t whole = r.db_file_bytes > 0 ? r.db_file_bytes : r.stored_bytes;
  out << "\nby stream kind (share of the " << (r.db_file_bytes > 0 ? "file" : "stored bytes")
      << "):\n";
  Table streams({"kind", "blocks", "bytes", "share"});
  for (const auto& s : r.streams) {
    streams.add({s.stream, integer(s.blocks), integer(s.bytes), percent(s.bytes, whole)});
  }
  streams.add({"models", integer(r.model_sharing.models), integer(r.model_bytes),
               percent(r.model_bytes, whole)});
  streams.add(
      {"headers", integer(r.clips), integer(r.header_bytes), percent(r.header_bytes, whole)});
  streams.add({"skeletons", integer(r.skeletons), integer(r.skeleton_bytes),
               percent(r.skeleton_bytes, whole)});
  streams.add({"metadata", "", integer(r.metadata_bytes), percent(r.metadata_bytes, whole)});
  if (r.db_file_bytes > 0) {
    streams.add({"sqlite overhead", "", integer(r.sqlite_overhead_bytes),
                 percent(r.sqlite_overhead_bytes, whole)});
    streams.add({"file", "", integer(r.db_file_bytes), "100.0%"});
  }
  streams.print(out);

  out << "\nby collection:\n";
  Table collections({"collection", "clips", "frames", "source", "stored", "ratio"});
  for (const auto& c : r.collections) {
    collections.add({c.collection, integer(c.clips), integer(c.frames), integer(c.source_bytes),
                     integer(c.stored_bytes),
                     ratio_text(ratio_of(c.raw_f32_bytes, c.stored_bytes))});
  }
  collections.print(out);

  out << "\nby skeleton:\n";
  Table skeletons({"skeleton", "joints", "clips", "frames", "stored", "ratio"});
  for (const auto& s : r.skeleton_usage) {
    skeletons.add({integer(s.skeleton_id), integer(s.joints), integer(s.clips), integer(s.frames),
                   integer(s.stored_bytes), ratio_text(ratio_of(s.raw_f32_bytes, s.stored_bytes))});
  }
  skeletons.print(out);

  out << "\nby codec variant:\n";
  Table variants({"variant", "clips", "frames", "stored", "ratio"});
  for (const auto& v : r.variants) {
    variants.add({v.variant, integer(v.clips), integer(v.frames), integer(v.stored_bytes),
                  ratio_text(ratio_of(v.raw_f32_bytes, v.stored_bytes))});
  }
  variants.print(out);

  const store::ModelSharing& m = r.model_sharing;
  out << "\nmodel sharing: " << counted(m.models, "model") << " (" << m.model_bytes << " bytes), "
      << counted(m.segments, "segment") << " (" << m.segments_with_model << " with a model), "
      << m.shared_models << " used by more than one clip\n";
  if (m.models > 0) {
    out << "  clips per model: min " << m.clips_per_model_min << ", mean "
        << fixed(m.clips_per_model_mean, 2) << ", max " << m.clips_per_model_max << '\n';
    out << "  saved against one model per clip (estimate): " << m.bytes_saved_estimate
        << " bytes\n";
  }

  out << "\nerror targets:";
  for (const auto& t : r.errors.targets) {
    out << (&t == &r.errors.targets.front() ? " " : ", ")
        << target_text(t.kind, t.value, t.tolerance_cap)
        << (t.shell_distance > 0.0 ? " on shell " + number(t.shell_distance) : std::string())
        << " (" << t.clips << " clips)";
  }
  out << '\n';
  Table errors({"achieved", "clips", "min", "median", "p90", "max"});
  print_distribution(errors, "d", r.errors.distortion, 2);
  print_distribution(errors, "max_err", r.errors.max_err, 4);
  print_distribution(errors, "error on own metric", r.errors.metric_max_err, 4);
  print_distribution(errors, "that / tolerance", r.errors.tolerance_use, 3);
  print_distribution(errors, "d / target", r.errors.distortion_use, 3);
  errors.print(out);

  if (!r.top_clips.empty()) {
    out << "\ntop " << r.top_clips.size() << " clips by stored bytes:\n";
    print_clip_list(out, r.top_clips);
  }
  if (!r.worst_clips.empty()) {
    out << "\nworst " << r.worst_clips.size() << " clips by target use:\n";
    print_clip_list(out, r.worst_clips);
  }

  const store::SqliteUsage& s = r.sqlite;
  out << "\nsqlite: page size " << s.page_size << ", " << s.page_count << " pages ("
      << s.freelist_pages << " free), main file " << s.main_file_bytes << " bytes, WAL "
      << s.wal_file_bytes << " bytes\n";
  if (s.dbstat) {
    Table btrees({"b-tree", "pages", "bytes", "payload", "unused"});
    for (const auto& b : s.btrees) {
      btrees.add({b.name + (b.index ? " (index)" : ""), integer(b.pages), integer(b.bytes),
                  integer(b.payload_bytes), integer(b.unused_bytes)});
    }
    btrees.print(out);
  } else {
    out << "  (this SQLite has no dbstat table: no breakdown by b-tree)\n";
  }
  if (r.clip) print_clip_detail(out, *r.clip);
}

// ---- CSV: section,item,key,value ----

class CsvWriter {
 public:
  explicit CsvWriter(std::ostream& out) : out_(out) { out_ << "section,item,key,value\n"; }
  using Value = std::variant<std::int64_t, double, std::string, bool>;
  void row(const std::string& section, const std::string& item, const std::string& key,
           const Value& value) {
    out_ << field(section) << ',' << field(item) << ',' << field(key) << ',';
    if (const auto* i = std::get_if<std::int64_t>(&value)) {
      out_ << *i;
    } else if (const auto* d = std::get_if<double>(&value)) {
      out_ << number(*d);
    } else if (const auto* b = std::get_if<bool>(&value)) {
      out_ << (*b ? "true" : "false");
    } else {
      out_ << field(std::get<std::string>(value));
    }
    out_ << '\n';
  }

 private:
  // RFC 4180: a field with a comma, quote or line break is quoted, quotes doubled.
  static std::string field(const std::string& text) {
    if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
    std::string quoted = "\"";
    for (char ch : text) {
      if (ch == '"') quoted += '"';
      quoted += ch;
    }
    return quoted + '"';
  }
  std::ostream& out_;
};

void csv_distribution(CsvWriter& csv, const std::string& name, const store::Distribution& d) {
  csv.row("errors", name, "count", d.count);
  csv.row("errors", name, "min", d.min);
  csv.row("errors", name, "median", d.median);
  csv.row("errors", name, "p90", d.p90);
  csv.row("errors", name, "max", d.max);
}

void csv_clip(CsvWriter& csv, const std::string& section, std::size_t rank,
              const store::ClipRecord& c) {
  const std::string item = label(c);
  csv.row(section, item, "rank", static_cast<std::int64_t>(rank));
  csv.row(section, item, "id", c.id);
  csv.row(section, item, "frames", c.frames);
  csv.row(section, item, "raw_f32_bytes", c.raw_f32_bytes);
  csv.row(section, item, "source_bytes", c.source_bytes);
  csv.row(section, item, "stored_bytes", c.stored_bytes);
  csv.row(section, item, "ratio", ratio_of(c.raw_f32_bytes, c.stored_bytes));
  csv.row(section, item, "error_target_kind", c.error_target_kind);
  csv.row(section, item, "error_target", c.error_target);
  csv.row(section, item, "tolerance_cap", c.tolerance_cap);
  csv.row(section, item, "error_metric", service::metric_label(c));
  csv.row(section, item, "metric_max_err", c.metric_max_err);
  csv.row(section, item, "max_err", c.max_err);
  csv.row(section, item, "d", c.distortion);
  csv.row(section, item, "target_use", store::target_use(c));
}

void csv_model(CsvWriter& csv, const std::string& section, const store::ModelUsage& m) {
  const std::string item = integer(m.model_id);
  csv.row(section, item, "skeleton_id", m.skeleton_id);
  csv.row(section, item, "kind", m.kind);
  csv.row(section, item, "components", static_cast<std::int64_t>(m.components));
  csv.row(section, item, "bytes", m.bytes);
  csv.row(section, item, "segments", m.segments);
  csv.row(section, item, "clips", m.clips);
}

void print_csv(const store::StorageReport& r, std::ostream& out) {
  CsvWriter csv(out);
  csv.row("total", "", "clips", r.clips);
  csv.row("total", "", "frames", r.frames);
  csv.row("total", "", "duration_s", r.duration_s);
  csv.row("total", "", "raw_f32_bytes", r.raw_f32_bytes);
  csv.row("total", "", "source_bytes", r.source_bytes);
  csv.row("total", "", "stored_bytes", r.stored_bytes);
  csv.row("total", "", "db_file_bytes", r.db_file_bytes);
  csv.row("total", "", "ratio", ratio_of(r.raw_f32_bytes, r.stored_bytes));
  csv.row("total", "", "ratio_vs_source", ratio_of(r.source_bytes, r.stored_bytes));
  csv.row("total", "", "bytes_per_second", bytes_per_second(r.stored_bytes, r.duration_s));

  for (const auto& s : r.streams) {
    csv.row("stream", s.stream, "blocks", s.blocks);
    csv.row("stream", s.stream, "bytes", s.bytes);
  }
  csv.row("stream", "models", "count", r.model_sharing.models);
  csv.row("stream", "models", "bytes", r.model_bytes);
  csv.row("stream", "headers", "bytes", r.header_bytes);
  csv.row("stream", "skeletons", "count", r.skeletons);
  csv.row("stream", "skeletons", "bytes", r.skeleton_bytes);
  csv.row("stream", "metadata", "bytes", r.metadata_bytes);
  csv.row("stream", "sqlite", "bytes", r.sqlite_overhead_bytes);

  for (const auto& c : r.collections) {
    csv.row("collection", c.collection, "clips", c.clips);
    csv.row("collection", c.collection, "frames", c.frames);
    csv.row("collection", c.collection, "raw_f32_bytes", c.raw_f32_bytes);
    csv.row("collection", c.collection, "source_bytes", c.source_bytes);
    csv.row("collection", c.collection, "stored_bytes", c.stored_bytes);
    csv.row("collection", c.collection, "ratio", ratio_of(c.raw_f32_bytes, c.stored_bytes));
  }
  for (const auto& s : r.skeleton_usage) {
    const std::string item = integer(s.skeleton_id);
    csv.row("skeleton", item, "joints", static_cast<std::int64_t>(s.joints));
    csv.row("skeleton", item, "definition_bytes", s.definition_bytes);
    csv.row("skeleton", item, "clips", s.clips);
    csv.row("skeleton", item, "frames", s.frames);
    csv.row("skeleton", item, "raw_f32_bytes", s.raw_f32_bytes);
    csv.row("skeleton", item, "stored_bytes", s.stored_bytes);
    csv.row("skeleton", item, "ratio", ratio_of(s.raw_f32_bytes, s.stored_bytes));
  }
  for (const auto& v : r.variants) {
    csv.row("variant", v.variant, "clips", v.clips);
    csv.row("variant", v.variant, "frames", v.frames);
    csv.row("variant", v.variant, "raw_f32_bytes", v.raw_f32_bytes);
    csv.row("variant", v.variant, "stored_bytes", v.stored_bytes);
    csv.row("variant", v.variant, "ratio", ratio_of(v.raw_f32_bytes, v.stored_bytes));
  }

  const store::ModelSharing& m = r.model_sharing;
  csv.row("model_sharing", "", "models", m.models);
  csv.row("model_sharing", "", "model_bytes", m.model_bytes);
  csv.row("model_sharing", "", "segments", m.segments);
  csv.row("model_sharing", "", "segments_with_model", m.segments_with_model);
  csv.row("model_sharing", "", "shared_models", m.shared_models);
  csv.row("model_sharing", "", "clips_per_model_min", m.clips_per_model_min);
  csv.row("model_sharing", "", "clips_per_model_mean", m.clips_per_model_mean);
  csv.row("model_sharing", "", "clips_per_model_max", m.clips_per_model_max);
  csv.row("model_sharing", "", "bytes_saved_estimate", m.bytes_saved_estimate);
  for (const auto& u : m.most_shared) csv_model(csv, "model", u);

  for (const auto& t : r.errors.targets) {
    const std::string item =
        target_text(t.kind, t.value, t.tolerance_cap) +
        (t.shell_distance > 0.0 ? " shell " + number(t.shell_distance) : std::string());
    csv.row("error_target", item, "kind", t.kind);
    csv.row("error_target", item, "value", t.value);
    csv.row("error_target", item, "tolerance_cap", t.tolerance_cap);
    csv.row("error_target", item, "shell_distance", t.shell_distance);
    csv.row("error_target", item, "clips", t.clips);
  }
  csv_distribution(csv, "d", r.errors.distortion);
  csv_distribution(csv, "max_err", r.errors.max_err);
  csv_distribution(csv, "metric_max_err", r.errors.metric_max_err);
  csv_distribution(csv, "tolerance_use", r.errors.tolerance_use);
  csv_distribution(csv, "distortion_use", r.errors.distortion_use);
  for (std::size_t i = 0; i < r.top_clips.size(); ++i) {
    csv_clip(csv, "top_clip", i + 1, r.top_clips[i]);
  }
  for (std::size_t i = 0; i < r.worst_clips.size(); ++i) {
    csv_clip(csv, "worst_clip", i + 1, r.worst_clips[i]);
  }

  const store::SqliteUsage& s = r.sqlite;
  csv.row("sqlite", "", "page_size", s.page_size);
  csv.row("sqlite", "", "page_count", s.page_count);
  csv.row("sqlite", "", "freelist_pages", s.freelist_pages);
  csv.row("sqlite", "", "other_pages", s.other_pages);
  csv.row("sqlite", "", "main_file_bytes", s.main_file_bytes);
  csv.row("sqlite", "", "wal_file_bytes", s.wal_file_bytes);
  csv.row("sqlite", "", "dbstat", s.dbstat);
  for (const auto& b : s.btrees) {
    csv.row("btree", b.name, "index", b.index);
    csv.row("btree", b.name, "pages", b.pages);
    csv.row("btree", b.name, "bytes", b.bytes);
    csv.row("btree", b.name, "payload_bytes", b.payload_bytes);
    csv.row("btree", b.name, "unused_bytes", b.unused_bytes);
  }

  if (!r.clip) return;
  const store::ClipDetail& d = *r.clip;
  csv_clip(csv, "clip", 1, d.record);
  const std::string item = label(d.record);
  csv.row("clip", item, "header_bytes", d.header_bytes);
  csv.row("clip", item, "metadata_bytes", d.metadata_bytes);
  csv.row("clip", item, "shared_bytes", d.shared_bytes);
  for (const auto& st : d.streams) {
    csv.row("clip_stream", st.stream, "blocks", st.blocks);
    csv.row("clip_stream", st.stream, "bytes", st.bytes);
  }
  for (const auto& sg : d.segments) {
    const std::string segment = integer(sg.segment_id);
    csv.row("clip_segment", segment, "first_frame", sg.first_frame);
    csv.row("clip_segment", segment, "frame_count", sg.frame_count);
    csv.row("clip_segment", segment, "model_id",
            sg.model_id ? CsvWriter::Value(*sg.model_id) : CsvWriter::Value(std::string()));
    csv.row("clip_segment", segment, "variant", sg.variant);
    csv.row("clip_segment", segment, "blocks", sg.blocks);
    csv.row("clip_segment", segment, "block_bytes", sg.block_bytes);
  }
  for (const auto& cm : d.models) csv_model(csv, "clip_model", cm);
}

int run_report(const ReportArgs& args, Io& io) {
  auto archive = open_archive(args.db);
  if (!archive) return fail(io, archive.error());
  store::ReportOptions options;
  options.top = args.top;
  if (!args.clip.empty()) {
    auto record = (*archive)->resolve_clip(args.clip);
    if (!record) return fail(io, record.error());
    options.clip_id = record->id;
  }
  auto r = service::storage_report(**archive, std::move(options));
  if (!r) return fail(io, r.error());
  if (args.json) {
    io.out << service::storage_report_json(*r).dump(2, ' ', false,
                                                    nlohmann::json::error_handler_t::replace)
           << '\n';
  } else if (args.csv) {
    print_csv(*r, io.out);
  } else {
    print_text(*r, (*archive)->name(), io.out);
  }
  return kExitOk;
}

}  // namespace

CommandBody setup_report(CLI::App& app) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* sub = app.add_subcommand("report", "where the archive's bytes go");
  add_db_option(*sub, args->db);
  auto* json = sub->add_flag("--json", args->json, "print a JSON object");
  sub->add_flag("--csv", args->csv, "print CSV rows section,item,key,value")->excludes(json);
  sub->add_option("--top", args->top, "clips in the top and worst lists")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{1000000}))
      ->capture_default_str();
  sub->add_option("--clip", args->clip, "add the detail of one clip (name or id)");
  return [args](Io& io) { return run_report(*args, io); };
}

}  // namespace mocarc::cli
