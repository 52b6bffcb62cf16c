// Running the command line in-process, as the CLI tests do: status, stdout and stderr.
#pragma once

#include <sstream>
#include <string>
#include <vector>

#include "app.h"

namespace mocarc::cli {

struct CliRun {
  int status;
  std::string out, err;
};

inline CliRun mocarc(std::vector<std::string> args) {
  args.insert(args.begin(), "mocarc");
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  std::ostringstream out, err;
  const int status = run(static_cast<int>(argv.size()), argv.data(), out, err);
  return {status, out.str(), err.str()};
}

}  // namespace mocarc::cli
