// mocarc copy SRC DST: every clip of one archive into another (a file or a PostgreSQL URI
// each), without re-encoding (service/copy.h).
#include "command.h"
#include "service/copy.h"

namespace mocarc::cli {

namespace {

struct CopyArgs {
  std::string source;
  std::string destination;
};

int run_copy(const CopyArgs& args, Io& io) {
  auto source = store::Archive::open(args.source, store::Archive::OpenMode::kMustExist);
  if (!source) return fail(io, source.error());
  auto destination = store::Archive::open(args.destination);
  if (!destination) return fail(io, destination.error());
  auto summary = service::copy_archive(**source, **destination);
  if (!summary) return fail(io, summary.error());
  io.out << "copy: " << summary->copied << " clips (" << summary->frames << " frames) from "
         << (*source)->name() << " to " << (*destination)->name() << ", " << summary->already_there
         << " already there\n";
  return kExitOk;
}

}  // namespace

CommandBody setup_copy(CLI::App& app) {
  auto args = std::make_shared<CopyArgs>();
  CLI::App* sub = app.add_subcommand(
      "copy", "copy every clip into another archive (file or postgresql:// URI), not re-encoded");
  sub->add_option("SRC", args->source, "the archive to copy from")->required();
  sub->add_option("DST", args->destination, "the archive to copy into (created if new)")
      ->required();
  return [args](Io& io) { return run_copy(*args, io); };
}

}  // namespace mocarc::cli
