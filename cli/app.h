// The mocarc command line: parses arguments and runs one subcommand. Kept in a library so that
// tests can run it in-process and check its messages and exit codes.
#pragma once

#include <iosfwd>

namespace mocarc::cli {

int run(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace mocarc::cli
