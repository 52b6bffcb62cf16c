// Writing a decoded range in the formats `extract` offers: BVH (the source's skeleton and channel
// layout), CSV (a `frame` column, then one column per channel named JOINT.Xrotation and so on) and
// JSON (skeleton, frame time, first frame index, and per frame the channel values and the global
// positions of every joint and End Site).
#pragma once

#include <cstdint>
#include <ostream>
#include <span>
#include <string_view>

#include "core/error.h"
#include "motion/clip.h"
#include "motion/skeleton.h"

namespace mocarc::service {

enum class ExportFormat { kBvh, kCsv, kJson, kNpy };  // kNpy: service/npy_export.h

Result<ExportFormat> parse_export_format(std::string_view name);

// `first_frame` is the index in the clip of the range's first frame. `rows`: the clip's channel
// rows (motion::PoseChannels::all_rows) where the caller has them already (the server keeps them
// with its decoded tiles); empty, they are worked out here.
void write_export(std::ostream& out, ExportFormat format, const motion::Skeleton& skeleton,
                  const motion::Clip& clip, std::int64_t first_frame,
                  std::span<const double> rows = {});

}  // namespace mocarc::service
