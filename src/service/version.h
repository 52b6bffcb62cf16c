// The mocarc version, for --version and reports.
#pragma once

namespace mocarc::service {

const char* version();

}  // namespace mocarc::service
