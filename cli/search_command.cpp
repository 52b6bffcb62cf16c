// mocarc search [--db FILE] (--like CLIP | --like-file FILE.bvh) [--frames A:B] [--top K]
//               [--collection C] [--same-skeleton] [--include-self] [--roles FILE] [--explain]
//               [--json]
#include <cstdio>
#include <nlohmann/json.hpp>

#include "command.h"
#include "service/search.h"

namespace mocarc::cli {

namespace {

struct SearchArgs {
  std::string db;
  service::SearchRequest request;
  std::string frames;
  std::string collection;
  std::string roles_file;
  bool explain = false;
  bool json = false;
};

int run_search(SearchArgs args, Io& io) {
  service::SearchRequest& request = args.request;
  if (!args.frames.empty()) request.frames = args.frames;
  if (!args.collection.empty()) request.collection = args.collection;
  if (!args.roles_file.empty()) {
    auto roles = service::load_role_overrides(args.roles_file);
    if (!roles) return fail(io, roles.error());
    request.roles = std::move(*roles);
  }
  if (Status st = request.validate(); !st) return fail(io, st.error());
  auto archive = open_archive(args.db);
  if (!archive) return fail(io, archive.error());
  auto result = service::search_archive(**archive, request);
  if (!result) return fail(io, result.error());
  if (args.json) {
    nlohmann::json doc = service::search_json(*result);
    if (!args.explain) doc.erase("left_out");
    io.out << doc.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
    return kExitOk;
  }
  char line[640];
  std::snprintf(line, sizeof line, "%4s  %6s  %-50s %16s %10s\n", "rank", "id", "clip", "frames",
                "distance");
  io.out << line;
  for (const service::SearchHit& h : result->hits) {
    const std::string clip = h.collection + "/" + h.name;
    const std::string frames = std::to_string(h.first_frame) + ":" + std::to_string(h.end_frame);
    std::snprintf(line, sizeof line, "%4d  %6lld  %-50s %16s %10.4f\n", h.rank,
                  static_cast<long long>(h.clip_id), clip.c_str(), frames.c_str(), h.distance);
    io.out << line;
  }
  if (args.explain) {
    io.out << "searched " << result->clips_searched << " clips (" << result->samples_searched
           << " samples) for " << result->query << " frames " << result->first_frame << ":"
           << result->end_frame << (result->whole_clip ? " (whole clip)" : " (a range)") << " in "
           << static_cast<long long>(result->seconds * 1000.0 + 0.5) << " ms\n";
    for (const service::LeftOutClip& c : result->left_out) {
      io.out << "left out: " << c.collection << "/" << c.name << " (id " << c.clip_id
             << "): " << c.reason << '\n';
    }
  }
  return kExitOk;
}

}  // namespace

CommandBody setup_search(CLI::App& app) {
  auto args = std::make_shared<SearchArgs>();
  CLI::App* sub = app.add_subcommand("search", "find clips and ranges that move like an example");
  add_db_option(*sub, args->db);
  sub->add_option("--like", args->request.like, "the example: a clip's name or id");
  sub->add_option("--like-file", args->request.like_file, "the example: a BVH file");
  sub->add_option("--frames", args->frames,
                  "A:B of the example, 0-based, B exclusive; matched anywhere in other clips");
  sub->add_option("--top", args->request.top, "how many matches")->capture_default_str();
  sub->add_option("--collection", args->collection, "search only this collection");
  sub->add_flag("--same-skeleton", args->request.same_skeleton,
                "only clips of the example's skeleton");
  sub->add_flag("--include-self", args->request.include_self, "the example's clip may match");
  sub->add_option("--roles", args->roles_file,
                  "a role mapping file for --like-file's skeleton (docs/search.md)");
  sub->add_flag("--explain", args->explain, "say what was searched and which clips were left out");
  sub->add_flag("--json", args->json, "JSON output");
  return [args](Io& io) { return run_search(*args, io); };
}

}  // namespace mocarc::cli
