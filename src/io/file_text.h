// Reading a whole source file, with the size cap and a clear error.
#pragma once

#include <string>

#include "core/error.h"

namespace mocarc::io {

Result<std::string> read_file_text(const std::string& path);

}  // namespace mocarc::io
