// mocarc ls [--db FILE] [--collection NAME] [--name GLOB] [--skeleton ID] [--min-frames N]
//           [--max-frames N] [--limit N] [--offset N] [--json]
#include <cstdio>
#include <nlohmann/json.hpp>

#include "command.h"
#include "service/clip_filter.h"
#include "service/clip_json.h"

namespace mocarc::cli {

namespace {

struct LsArgs {
  std::string db;
  service::ClipFilterText filter;  // the same filters, and parser, as the server's /clips
  bool json = false;
};

double fps_of(const store::ClipRecord& c) {
  return c.frame_time_s > 0 ? 1.0 / c.frame_time_s : 0.0;
}

int run_ls(const LsArgs& args, Io& io) {
  auto query = service::parse_clip_filter(args.filter, service::FilterSpelling::kFlags);
  if (!query) return fail(io, query.error());
  auto archive = open_archive(args.db);
  if (!archive) return fail(io, archive.error());
  auto page = (*archive)->query_clips(*query);
  if (!page) return fail(io, page.error());
  const std::vector<store::ClipRecord>& clips = page->clips;
  if (args.json) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& c : clips) out.push_back(service::clip_json(c));
    io.out << out.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
    return kExitOk;
  }
  char line[512];
  // metric: what the tolerance held (joints or ACL's shell), metric_err the error reached on it.
  std::snprintf(line, sizeof line, "%6s  %-12s %-40s %8s %6s %6s %12s %10s %9s %10s %-12s %10s\n",
                "id", "collection", "name", "frames", "fps", "joints", "raw_f32", "stored", "ratio",
                "max_err", "metric", "metric_err");
  io.out << line;
  for (const auto& c : clips) {
    const double ratio =
        c.stored_bytes > 0 ? static_cast<double>(c.raw_f32_bytes) / c.stored_bytes : 0.0;
    std::snprintf(
        line, sizeof line,
        "%6lld  %-12s %-40s %8lld %6.1f %6d %12lld %10lld  1:%-6.1f %10.4g %-12s %10.4g\n",
        static_cast<long long>(c.id), c.collection.c_str(), c.name.c_str(),
        static_cast<long long>(c.frames), fps_of(c), c.joints,
        static_cast<long long>(c.raw_f32_bytes), static_cast<long long>(c.stored_bytes), ratio,
        c.max_err, service::metric_label(c).c_str(), c.metric_max_err);
    io.out << line;
  }
  return kExitOk;
}

}  // namespace

CommandBody setup_ls(CLI::App& app) {
  auto args = std::make_shared<LsArgs>();
  CLI::App* sub = app.add_subcommand("ls", "list archived clips");
  add_db_option(*sub, args->db);
  service::ClipFilterText& f = args->filter;
  sub->add_option("--collection", f.collection, "only this collection");
  sub->add_option("--name", f.name, "names matching this glob (* ? [a-z]; * matches / too)");
  sub->add_option("--skeleton", f.skeleton, "only clips of this skeleton id");
  sub->add_option("--min-frames", f.min_frames, "at least this many frames");
  sub->add_option("--max-frames", f.max_frames, "at most this many frames");
  sub->add_option("--limit", f.limit, "at most this many clips");
  sub->add_option("--offset", f.offset, "skip this many matching clips first");
  sub->add_flag("--json", args->json, "print a JSON array");
  return [args](Io& io) { return run_ls(*args, io); };
}

}  // namespace mocarc::cli
