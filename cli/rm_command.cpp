// mocarc rm [--db FILE] CLIP...
#include "command.h"

namespace mocarc::cli {

namespace {

struct RmArgs {
  std::string db;
  std::vector<std::string> clips;
};

int run_rm(const RmArgs& args, Io& io) {
  auto archive = open_archive(args.db);
  if (!archive) return fail(io, archive.error());
  int status = kExitOk;
  for (const std::string& name : args.clips) {
    auto record = (*archive)->resolve_clip(name);
    if (!record) {
      status = std::max(status, fail(io, record.error()));
      continue;
    }
    if (Status st = (*archive)->remove_clip(record->id); !st) {
      status = std::max(status, fail(io, st.error()));
      continue;
    }
    io.out << "removed " << record->collection << "/" << record->name << " (id " << record->id
           << ")\n";
  }
  return status;
}

}  // namespace

CommandBody setup_rm(CLI::App& app) {
  auto args = std::make_shared<RmArgs>();
  CLI::App* sub = app.add_subcommand("rm", "remove clips (and what only they used)");
  add_db_option(*sub, args->db);
  sub->add_option("CLIP", args->clips, "clip names or ids")->required();
  return [args](Io& io) { return run_rm(*args, io); };
}

}  // namespace mocarc::cli
