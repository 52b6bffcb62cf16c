// ASF/AMC reader (Acclaim skeleton and motion, as CMU and HDM05 write them), producing the same
// Skeleton and Clip as the BVH reader so that the clip exports as BVH.
#pragma once

#include <string>
#include <string_view>

#include "core/error.h"
#include "io/motion_file.h"

namespace mocarc::io {

Result<MotionFile> read_asf_amc(std::string_view asf_text, std::string_view asf_name,
                                std::string_view amc_text, std::string_view amc_name);
Result<MotionFile> read_asf_amc_files(const std::string& asf_path, const std::string& amc_path);

}  // namespace mocarc::io
