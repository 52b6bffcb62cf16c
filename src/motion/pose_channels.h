// The mapping between one source frame of channel values (a BVH MOTION row: positions in source
// units, rotations in degrees) and the clip's rotations and translations.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "motion/clip.h"
#include "motion/euler_anchor.h"
#include "motion/skeleton.h"

namespace mocarc::motion {

class PoseChannels {
 public:
  explicit PoseChannels(const Skeleton& skeleton);

  const Skeleton& skeleton() const { return skeleton_; }
  int channel_count() const { return channel_count_; }
  // Reads one row of `channel_count()` values into frame `f` of `clip`.
  void to_clip(const double* values, Clip& clip, std::size_t f) const;
  // Writes frame `f` of `clip` as one row: each joint's angles are the set nearest its
  // reference angles in `references` (advanced to `f`).
  void from_clip(const Clip& clip, std::size_t f, double* values,
                 const EulerReferences& references) const;

  // All frames as rows, with the clip's Euler anchors.
  std::vector<double> all_rows(const Clip& clip) const;

  // The anchors that keep each rotation channel continuous from frame to frame, as a source
  // without angles of its own (or one whose angles are not kept) would be written.
  std::vector<EulerAnchor> continuous_anchors(const Clip& clip) const;

  // Notes the anchors of a source's rows, given one at a time in frame order
  // (euler_anchor.h).
  class AnchorFinder {
   public:
    explicit AnchorFinder(const PoseChannels& channels);
    void add_row(const double* values);
    std::vector<EulerAnchor> take() { return std::move(anchors_); }

   private:
    const PoseChannels& channels_;
    std::vector<double> followed_;  // the source's rows with its wraps taken out
    std::vector<std::array<std::int32_t, 3>> degrees_;
    std::vector<EulerAnchor> anchors_;
    std::uint32_t frame_ = 0;
  };

 private:
  struct JointLayout {
    int first_channel = 0;
    RotationOrder order;
    int rotation_channel[3] = {-1, -1, -1};  // channel index of each rotation axis slot
    int position_channel[3] = {-1, -1, -1};  // channel index of X, Y, Z position, or -1
    int translated_slot = -1;                // index in Clip::translated_joints, or -1
  };
  const Skeleton& skeleton_;
  std::vector<JointLayout> layout_;
  int channel_count_ = 0;
};

// A clip built from `frames` rows of channel values, with their Euler anchors.
Clip clip_from_rows(const Skeleton& skeleton, double frame_time_s, const std::vector<double>& rows,
                    std::size_t frames);
// The same without the anchors, for a caller that has its own or measures positions alone.
Clip frames_from_rows(const Skeleton& skeleton, double frame_time_s,
                      const std::vector<double>& rows, std::size_t frames);

// A clip's rows in frame order, for writers: the rows given (frames x channels), or else each
// frame's worked out when it is asked for, so that a long clip's rows are never all held.
class ChannelRows {
 public:
  ChannelRows(const PoseChannels& channels, const Clip& clip, std::span<const double> given);
  // Frame f's channel_count() values; without rows given, f must not decrease from call to
  // call, and the pointer holds until the next call.
  const double* row(std::size_t f);

 private:
  const PoseChannels& channels_;
  const Clip& clip_;
  std::span<const double> given_;
  EulerReferences references_;
  std::vector<double> own_;  // the last frame worked out
};

}  // namespace mocarc::motion
