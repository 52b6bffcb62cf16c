// mocarc reindex [--db FILE] [--collection C] [--roles FILE]
#include "command.h"
#include "service/search.h"

namespace mocarc::cli {

namespace {

struct ReindexArgs {
  std::string db;
  std::string collection;
  std::string roles_file;
};

int run_reindex(const ReindexArgs& args, Io& io) {
  search::RoleOverrides roles;
  if (!args.roles_file.empty()) {
    auto parsed = service::load_role_overrides(args.roles_file);
    if (!parsed) return fail(io, parsed.error());
    roles = std::move(*parsed);
  }
  auto archive = open_archive(args.db);
  if (!archive) return fail(io, archive.error());
  std::optional<std::string> collection;
  if (!args.collection.empty()) collection = args.collection;
  auto summary = service::reindex_archive(**archive, collection, roles);
  if (!summary) return fail(io, summary.error());
  for (const std::string& p : summary->problems) io.err << "mocarc: " << p << '\n';
  io.out << "reindex: " << summary->indexed << " of " << summary->clips << " clips indexed";
  if (summary->without_roles > 0)
    io.out << ", " << summary->without_roles << " without body roles (search --explain says why)";
  if (summary->failed > 0) io.out << ", " << summary->failed << " failed";
  io.out << '\n';
  return summary->failed > 0 ? kExitPartial : kExitOk;
}

}  // namespace

CommandBody setup_reindex(CLI::App& app) {
  auto args = std::make_shared<ReindexArgs>();
  CLI::App* sub =
      app.add_subcommand("reindex", "compute the search features of archived clips anew");
  add_db_option(*sub, args->db);
  sub->add_option("--collection", args->collection, "only this collection");
  sub->add_option("--roles", args->roles_file, "a role mapping file (docs/search.md)");
  return [args](Io& io) { return run_reindex(*args, io); };
}

}  // namespace mocarc::cli
