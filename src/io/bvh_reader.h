// BVH reader for the grammar as real files use it. Errors say "FILE:LINE:COL: what is wrong".
#pragma once

#include <string>
#include <string_view>

#include "core/error.h"
#include "io/motion_file.h"

namespace mocarc::io {

// `file_name` is used only in messages.
Result<MotionFile> read_bvh(std::string_view text, std::string_view file_name);
Result<MotionFile> read_bvh_file(const std::string& path);

}  // namespace mocarc::io
