// mocarc ls [--db FILE] [--collection NAME] [--json]
#include <cstdio>
#include <nlohmann/json.hpp>

#include "command.h"

namespace mocarc::cli {

namespace {

struct LsArgs {
  std::string db;
  std::string collection;
  bool json = false;
};

double fps_of(const store::ClipRecord& c) {
  return c.frame_time_s > 0 ? 1.0 / c.frame_time_s : 0.0;
}

int run_ls(const LsArgs& args, Io& io) {
  auto archive = open_archive(args.db);
  if (!archive) return fail(io, archive.error());
  std::optional<std::string> collection;
  if (!args.collection.empty()) collection = args.collection;
  auto clips = (*archive)->list_clips(collection);
  if (!clips) return fail(io, clips.error());
  if (args.json) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& c : *clips) {
      out.push_back({{"id", c.id},
                     {"name", c.name},
                     {"collection", c.collection},
                     {"frames", c.frames},
                     {"fps", fps_of(c)},
                     {"frame_time_s", c.frame_time_s},
                     {"joints", c.joints},
                     {"channels", c.channels},
                     {"raw_f32_bytes", c.raw_f32_bytes},
                     {"stored_bytes", c.stored_bytes},
                     {"codec", c.codec},
                     {"codec_variant", c.codec_variant},
                     {"units", c.units},
                     {"error_target_kind", c.error_target_kind},
                     {"error_target", c.error_target},
                     {"max_err", c.max_err},
                     {"mean_err", c.mean_err},
                     {"d", c.distortion},
                     {"source_path", c.source_path}});
    }
    io.out << out.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
    return kExitOk;
  }
  char line[512];
  std::snprintf(line, sizeof line, "%6s  %-12s %-40s %8s %6s %6s %12s %10s %9s %10s\n", "id",
                "collection", "name", "frames", "fps", "joints", "raw_f32", "stored", "ratio",
                "max_err");
  io.out << line;
  for (const auto& c : *clips) {
    const double ratio =
        c.stored_bytes > 0 ? static_cast<double>(c.raw_f32_bytes) / c.stored_bytes : 0.0;
    std::snprintf(line, sizeof line,
                  "%6lld  %-12s %-40s %8lld %6.1f %6d %12lld %10lld  1:%-6.1f %10.4g\n",
                  static_cast<long long>(c.id), c.collection.c_str(), c.name.c_str(),
                  static_cast<long long>(c.frames), fps_of(c), c.joints,
                  static_cast<long long>(c.raw_f32_bytes), static_cast<long long>(c.stored_bytes),
                  ratio, c.max_err);
    io.out << line;
  }
  return kExitOk;
}

}  // namespace

CommandBody setup_ls(CLI::App& app) {
  auto args = std::make_shared<LsArgs>();
  CLI::App* sub = app.add_subcommand("ls", "list archived clips");
  add_db_option(*sub, args->db);
  sub->add_option("--collection", args->collection, "only this collection");
  sub->add_flag("--json", args->json, "print a JSON array");
  return [args](Io& io) { return run_ls(*args, io); };
}

}  // namespace mocarc::cli
