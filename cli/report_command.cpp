// mocarc report [--db FILE] [--json]
#include <cstdio>
#include <nlohmann/json.hpp>

#include "command.h"

namespace mocarc::cli {

namespace {

struct ReportArgs {
  std::string db;
  bool json = false;
};

double ratio_of(std::int64_t raw, std::int64_t stored) {
  return stored > 0 ? static_cast<double>(raw) / static_cast<double>(stored) : 0.0;
}

int run_report(const ReportArgs& args, Io& io) {
  auto archive = open_archive(args.db);
  if (!archive) return fail(io, archive.error());
  auto r = (*archive)->report();
  if (!r) return fail(io, r.error());
  const double ratio = ratio_of(r->raw_f32_bytes, r->stored_bytes);
  const double bytes_per_second = r->duration_s > 0 ? r->stored_bytes / r->duration_s : 0.0;
  if (args.json) {
    nlohmann::json streams = nlohmann::json::object();
    for (const auto& s : r->streams) streams[s.stream] = {{"blocks", s.blocks}, {"bytes", s.bytes}};
    streams["headers"] = {{"bytes", r->header_bytes}};
    streams["skeletons"] = {{"count", r->skeletons}, {"bytes", r->skeleton_bytes}};
    streams["metadata"] = {{"bytes", r->metadata_bytes}};
    nlohmann::json collections = nlohmann::json::array();
    for (const auto& c : r->collections) {
      collections.push_back({{"collection", c.collection},
                             {"clips", c.clips},
                             {"frames", c.frames},
                             {"raw_f32_bytes", c.raw_f32_bytes},
                             {"stored_bytes", c.stored_bytes},
                             {"source_bytes", c.source_bytes},
                             {"ratio", ratio_of(c.raw_f32_bytes, c.stored_bytes)}});
    }
    nlohmann::json variants = nlohmann::json::array();
    for (const auto& v : r->variants) {
      variants.push_back({{"variant", v.variant},
                          {"clips", v.clips},
                          {"frames", v.frames},
                          {"raw_f32_bytes", v.raw_f32_bytes},
                          {"stored_bytes", v.stored_bytes},
                          {"ratio", ratio_of(v.raw_f32_bytes, v.stored_bytes)}});
    }
    io.out << nlohmann::json{{"clips", r->clips},
                             {"frames", r->frames},
                             {"duration_s", r->duration_s},
                             {"raw_f32_bytes", r->raw_f32_bytes},
                             {"source_bytes", r->source_bytes},
                             {"stored_bytes", r->stored_bytes},
                             {"db_file_bytes", r->db_file_bytes},
                             {"sqlite_overhead_bytes", r->db_file_bytes - r->stored_bytes},
                             {"ratio", ratio},
                             {"ratio_vs_source", ratio_of(r->source_bytes, r->stored_bytes)},
                             {"bytes_per_second", bytes_per_second},
                             {"by_stream", streams},
                             {"by_collection", collections},
                             {"by_codec_variant", variants}}
                  .dump(2, ' ', false, nlohmann::json::error_handler_t::replace)
           << '\n';
    return kExitOk;
  }
  char line[256];
  std::snprintf(line, sizeof line, "clips %lld, frames %lld, %.1f s of motion\n",
                static_cast<long long>(r->clips), static_cast<long long>(r->frames), r->duration_s);
  io.out << line;
  std::snprintf(line, sizeof line,
                "raw_f32_bytes %lld, source files %lld bytes, stored %lld bytes, file %lld bytes\n",
                static_cast<long long>(r->raw_f32_bytes), static_cast<long long>(r->source_bytes),
                static_cast<long long>(r->stored_bytes), static_cast<long long>(r->db_file_bytes));
  io.out << line;
  std::snprintf(line, sizeof line,
                "ratio 1:%.1f (vs source files 1:%.1f), %.0f bytes per second of motion\n", ratio,
                ratio_of(r->source_bytes, r->stored_bytes), bytes_per_second);
  io.out << line;
  io.out << "\nby stream:\n";
  auto row = [&](const std::string& name, std::int64_t bytes) {
    std::snprintf(line, sizeof line, "  %-14s %12lld bytes  %5.1f%%\n", name.c_str(),
                  static_cast<long long>(bytes),
                  r->stored_bytes > 0 ? 100.0 * bytes / r->stored_bytes : 0.0);
    io.out << line;
  };
  for (const auto& s : r->streams) row(s.stream, s.bytes);
  row("headers", r->header_bytes);
  row("skeletons", r->skeleton_bytes);
  row("metadata", r->metadata_bytes);
  std::snprintf(line, sizeof line, "  %-14s %12lld bytes (file size minus stored bytes)\n",
                "sqlite", static_cast<long long>(r->db_file_bytes - r->stored_bytes));
  io.out << line;
  io.out << "\nby collection:\n";
  for (const auto& c : r->collections) {
    std::snprintf(line, sizeof line, "  %-20s %5lld clips %9lld frames %12lld stored  1:%.1f\n",
                  c.collection.c_str(), static_cast<long long>(c.clips),
                  static_cast<long long>(c.frames), static_cast<long long>(c.stored_bytes),
                  ratio_of(c.raw_f32_bytes, c.stored_bytes));
    io.out << line;
  }
  io.out << "\nby codec variant:\n";
  for (const auto& v : r->variants) {
    std::snprintf(line, sizeof line, "  %-36s %5lld clips %9lld frames %12lld stored  1:%.1f\n",
                  v.variant.c_str(), static_cast<long long>(v.clips),
                  static_cast<long long>(v.frames), static_cast<long long>(v.stored_bytes),
                  ratio_of(v.raw_f32_bytes, v.stored_bytes));
    io.out << line;
  }
  return kExitOk;
}

}  // namespace

CommandBody setup_report(CLI::App& app) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* sub = app.add_subcommand("report", "where the archive's bytes go");
  add_db_option(*sub, args->db);
  sub->add_flag("--json", args->json, "print a JSON object");
  return [args](Io& io) { return run_report(*args, io); };
}

}  // namespace mocarc::cli
