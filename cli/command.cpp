#include "command.h"

#include <cstdlib>

namespace mocarc::cli {

int exit_status(ErrorCode code) {
  switch (code) {
    case ErrorCode::kUsage:
      return kExitUsage;
    case ErrorCode::kNotFound:
      return kExitNotFound;
    case ErrorCode::kCorrupt:
      return kExitCorrupt;
    default:
      return kExitPartial;
  }
}

int fail(Io& io, const Error& error) {
  io.err << "mocarc: " << error.message << '\n';
  return exit_status(error.code);
}

void add_db_option(CLI::App& sub, std::string& db) {
  sub.add_option("--db", db,
                 "archive: a file, or a PostgreSQL URI postgresql://user@host/db"
                 " (default: $MOCARC_DB, else mocarc.db)");
}

std::string resolve_db_path(const std::string& db_option) {
  if (!db_option.empty()) return db_option;
  if (const char* env = std::getenv("MOCARC_DB"); env && *env) return env;
  return "mocarc.db";
}

Result<std::unique_ptr<store::Archive>> open_archive(const std::string& db_option, bool create) {
  return store::Archive::open(
      resolve_db_path(db_option),
      create ? store::Archive::OpenMode::kCreate : store::Archive::OpenMode::kMustExist);
}

}  // namespace mocarc::cli
