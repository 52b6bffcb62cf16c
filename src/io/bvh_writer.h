// BVH writer: the skeleton's hierarchy, offsets and channel layout as the source had them, and
// the frames with enough digits that a round trip adds no error above 1e-6 of the values' range.
#pragma once

#include <ostream>
#include <span>
#include <string>

#include "motion/clip.h"
#include "motion/pose_channels.h"
#include "motion/skeleton.h"

namespace mocarc::io {

void write_bvh(std::ostream& out, const motion::Skeleton& skeleton, const motion::Clip& clip);
// The same from the clip's channel rows (motion::PoseChannels::all_rows), worked out already.
void write_bvh(std::ostream& out, const motion::Skeleton& skeleton, const motion::Clip& clip,
               std::span<const double> rows);
std::string write_bvh(const motion::Skeleton& skeleton, const motion::Clip& clip);

// The file in two parts, for a writer that formats its frames in pieces (service/export.h):
// everything before the first frame's values, then frames [begin, end) of `clip`, from `rows`
// as above or, empty, worked out here.
void append_bvh_head(std::string& out, const motion::Skeleton& skeleton, std::size_t frame_count,
                     double frame_time_s);
void append_bvh_frames(std::string& out, const motion::PoseChannels& channels,
                       const motion::Clip& clip, std::size_t begin, std::size_t end,
                       std::span<const double> rows);

}  // namespace mocarc::io
