#include "service/version.h"

namespace mocarc::service {

const char* version() { return "0.1.0"; }

}  // namespace mocarc::service
