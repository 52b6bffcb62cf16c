#include "app.h"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <iostream>

#include "command.h"
#include "service/version.h"

namespace mocarc::cli {

int run(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CLI::App app{"mocarc: a motion-capture archive (lossy PGA compression in one SQLite file)",
               "mocarc"};
  app.set_version_flag("--version", service::version());
  app.require_subcommand(1);
  CommandBody body;
  const std::pair<const char*, CommandBody (*)(CLI::App&)> commands[] = {
      {"ingest", setup_ingest}, {"ls", setup_ls},           {"extract", setup_extract},
      {"report", setup_report}, {"verify", setup_verify},   {"rm", setup_rm},
      {"copy", setup_copy},     {"bench", setup_bench},     {"serve", setup_serve},
      {"search", setup_search}, {"reindex", setup_reindex},
  };
  std::vector<std::pair<CLI::App*, CommandBody>> bodies;
  for (const auto& [name, setup] : commands) {
    (void)name;
    bodies.emplace_back(nullptr, setup(app));
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e, out, err);
    return code == 0 ? kExitOk : kExitUsage;
  }
  Io io{out, err, ::isatty(STDERR_FILENO) == 1 && &err == &std::cerr};
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    if (!app.got_subcommand(commands[i].first)) continue;
    try {
      return bodies[i].second(io);
    } catch (
        const std::exception& e) {  // out of memory, or a library's exception: still a clean exit
      err << "mocarc: " << commands[i].first << ": " << e.what() << '\n';
      return kExitPartial;
    }
  }
  return kExitUsage;
}

}  // namespace mocarc::cli
