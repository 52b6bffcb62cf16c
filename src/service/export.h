// Writing a decoded range in the formats `extract` offers: BVH (the source's skeleton and channel
// layout), CSV (a `frame` column, then one column per channel named JOINT.Xrotation and so on) and
// JSON (skeleton, frame time, first frame index, and per frame the channel values and the global
// positions of every joint and End Site).
#pragma once

#include <cstdint>
#include <ostream>
#include <span>
#include <string>
#include <string_view>

#include "core/error.h"
#include "motion/clip.h"
#include "motion/pose_channels.h"
#include "motion/skeleton.h"

namespace mocarc::service {

enum class ExportFormat { kBvh, kCsv, kJson, kNpy };  // kNpy: service/npy_export.h

Result<ExportFormat> parse_export_format(std::string_view name);

// A range's output in three parts, so that pieces of its frames can be formatted apart (on
// other threads: service/range_writer.h) and joined in order: the head (all before the first
// frame's values; it needs the range's frame count), the frames, piece by piece, and the tail.
// Its methods are const and may run on several threads at once.
class ExportFormatter {
 public:
  // The range: `frame_count` frames from frame `first_frame` of the clip.
  ExportFormatter(ExportFormat format, const motion::Skeleton& skeleton, std::int64_t first_frame,
                  std::int64_t frame_count);
  // With the decoded frames' frame time, which the head states.
  void append_head(std::string& out, double frame_time_s) const;
  // Frames [begin, end) of `clip`, whose frame 0 is frame `clip_first` of the stored clip.
  // `rows`: all of `clip`'s channel rows, or empty (as write_export takes them).
  void append_frames(std::string& out, const motion::Clip& clip, std::int64_t clip_first,
                     std::size_t begin, std::size_t end, std::span<const double> rows) const;
  void append_tail(std::string& out) const;

 private:
  ExportFormat format_;
  const motion::Skeleton& skeleton_;
  motion::PoseChannels channels_;
  std::int64_t first_frame_;
  std::int64_t frame_count_;
};

// `first_frame` is the index in the clip of the range's first frame. `rows`: the clip's channel
// rows (motion::PoseChannels::all_rows) where the caller has them already (the server keeps them
// with its decoded tiles); empty, they are worked out here.
void write_export(std::ostream& out, ExportFormat format, const motion::Skeleton& skeleton,
                  const motion::Clip& clip, std::int64_t first_frame,
                  std::span<const double> rows = {});

}  // namespace mocarc::service
