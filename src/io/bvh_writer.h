// BVH writer: the skeleton's hierarchy, offsets and channel layout as the source had them, and
// the frames with enough digits that a round trip adds no error above 1e-6 of the values' range.
#pragma once

#include <ostream>
#include <span>
#include <string>

#include "motion/clip.h"
#include "motion/skeleton.h"

namespace mocarc::io {

void write_bvh(std::ostream& out, const motion::Skeleton& skeleton, const motion::Clip& clip);
// The same from the clip's channel rows (motion::PoseChannels::all_rows), worked out already.
void write_bvh(std::ostream& out, const motion::Skeleton& skeleton, const motion::Clip& clip,
               std::span<const double> rows);
std::string write_bvh(const motion::Skeleton& skeleton, const motion::Clip& clip);

}  // namespace mocarc::io
