// mocarc verify [--db FILE]
#include "command.h"
#include "service/verify.h"

namespace mocarc::cli {

namespace {

int run_verify(const std::string& db, Io& io) {
  auto archive = open_archive(db);
  if (!archive) return fail(io, archive.error());
  auto summary = service::verify_archive(**archive);
  if (!summary) return fail(io, summary.error());
  for (const auto& p : summary->problems) io.err << "mocarc: " << p.where << ": " << p.what << '\n';
  if (!summary->problems.empty()) {
    io.out << "verify: " << summary->problems.size() << " problem(s) in " << summary->clips
           << " clips\n";
    return kExitCorrupt;
  }
  io.out << "verify: ok, " << summary->clips << " clips, " << summary->frames_decoded
         << " frames decoded\n";
  return kExitOk;
}

}  // namespace

CommandBody setup_verify(CLI::App& app) {
  auto db = std::make_shared<std::string>();
  CLI::App* sub = app.add_subcommand(
      "verify", "check the archive: integrity, checksums, a decode of every block");
  add_db_option(*sub, *db);
  return [db](Io& io) { return run_verify(*db, io); };
}

}  // namespace mocarc::cli
