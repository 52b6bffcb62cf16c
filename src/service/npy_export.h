// A decoded range as a NumPy .npy file (format 1.0,
// https://numpy.org/doc/stable/reference/generated/numpy.lib.format.html), for programs:
// little-endian float32, C order, which `numpy.load` reads as it is.
//   channels:  shape (frames, channels), columns in CSV's order (JOINT.Xrotation ...), in the
//              source's units and degrees;
//   positions: shape (frames, points, 3), global positions of the joints in order, then of the
//              End Sites in joint order (the order of JSON's "positions"), in source units.
// The names of the columns or points travel beside the file (npy has no place for them):
// channel_names() and point_names().
#pragma once

#include <ostream>
#include <span>
#include <string>
#include <vector>

#include "motion/clip.h"
#include "motion/pose_channels.h"
#include "motion/skeleton.h"

namespace mocarc::service {

// `rows` as write_export takes them (service/export.h).
void write_npy_channels(std::ostream& out, const motion::Skeleton& skeleton,
                        const motion::Clip& clip, std::span<const double> rows = {});
void write_npy_positions(std::ostream& out, const motion::Skeleton& skeleton,
                         const motion::Clip& clip);

// The channels file in two parts, for a writer that makes it in pieces (service/export.h): the
// header for `frames` frames, then the values of frames [begin, end) of `clip`.
std::string npy_channels_head(const motion::Skeleton& skeleton, std::size_t frames);
void append_npy_channel_frames(std::string& out, const motion::PoseChannels& channels,
                               const motion::Clip& clip, std::size_t begin, std::size_t end,
                               std::span<const double> rows);

// The file's size, for a Content-Length or a reserve.
std::size_t npy_channels_bytes(const motion::Skeleton& skeleton, std::size_t frames);
std::size_t npy_positions_bytes(const motion::Skeleton& skeleton, std::size_t frames);

// "Hips.Xposition", ... as CSV's header names them.
std::vector<std::string> channel_names(const motion::Skeleton& skeleton);
// The joints' names, then "JOINT.end_site" for each End Site.
std::vector<std::string> point_names(const motion::Skeleton& skeleton);

}  // namespace mocarc::service
