#include "app.h"

#include <ostream>

namespace mocarc::cli {

int run(int, const char* const*, std::ostream&, std::ostream& err) {
  err << "mocarc: not yet\n";
  return 2;
}

}  // namespace mocarc::cli
