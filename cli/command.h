// What every subcommand shares: the output streams, the archive path, and the mapping from the
// error vocabulary to the exit statuses of the contract (0 ok, 1 partial failure, 2 usage,
// 3 not found, 4 corrupt data).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <ostream>
#include <string>

#include "core/error.h"
#include "store/archive.h"

namespace mocarc::cli {

struct Io {
  std::ostream& out;
  std::ostream& err;
  bool err_is_terminal = false;
};

// A subcommand's body, run after a successful parse.
using CommandBody = std::function<int(Io&)>;

inline constexpr int kExitOk = 0;
inline constexpr int kExitPartial = 1;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitNotFound = 3;
inline constexpr int kExitCorrupt = 4;

int exit_status(ErrorCode code);
// Prints "mocarc: MESSAGE" to err and returns the matching exit status.
int fail(Io& io, const Error& error);

// Adds --db to a subcommand; the value falls back to $MOCARC_DB, then mocarc.db.
void add_db_option(CLI::App& sub, std::string& db);
std::string resolve_db_path(const std::string& db_option);
// Commands other than ingest open an existing archive only.
Result<std::unique_ptr<store::Archive>> open_archive(const std::string& db_option,
                                                     bool create = false);

CommandBody setup_ingest(CLI::App& app);
CommandBody setup_ls(CLI::App& app);
CommandBody setup_extract(CLI::App& app);
CommandBody setup_report(CLI::App& app);
CommandBody setup_verify(CLI::App& app);
CommandBody setup_rm(CLI::App& app);
CommandBody setup_copy(CLI::App& app);
CommandBody setup_bench(CLI::App& app);
CommandBody setup_serve(CLI::App& app);
CommandBody setup_search(CLI::App& app);
CommandBody setup_reindex(CLI::App& app);

}  // namespace mocarc::cli
