// ASF/AMC reader (Acclaim skeleton and motion, as CMU and HDM05 write them), producing the same
// Skeleton and Clip as the BVH reader so that the clip exports as BVH.
#pragma once

#include <string>
#include <string_view>

#include "core/error.h"
#include "io/motion_file.h"

namespace mocarc::io {

// The names are used only in messages, which say "FILE:LINE:COL: what is wrong". Lengths stay in
// the file's units (no `:units length` scaling); the frame time is 1/120 s, as the AMC has none.
// The conventions are at the top of io/asf_reader.h and io/amc_reader.h, the kinematics at the
// top of io/acclaim_layout.h.
Result<MotionFile> read_asf_amc(std::string_view asf_text, std::string_view asf_name,
                                std::string_view amc_text, std::string_view amc_name);
Result<MotionFile> read_asf_amc_files(const std::string& asf_path, const std::string& amc_path);

}  // namespace mocarc::io
