// The mapping between one source frame of channel values (a BVH MOTION row: positions in source
// units, rotations in degrees) and the clip's rotations and translations.
#pragma once

#include <vector>

#include "motion/clip.h"
#include "motion/skeleton.h"

namespace mocarc::motion {

class PoseChannels {
 public:
  explicit PoseChannels(const Skeleton& skeleton);

  int channel_count() const { return channel_count_; }
  // Reads one row of `channel_count()` values into frame `f` of `clip`.
  void to_clip(const double* values, Clip& clip, std::size_t f) const;
  // Writes frame `f` of `clip` as one row. With `previous` (the row of the frame before), angles
  // are chosen continuous with it, as the source usually is.
  void from_clip(const Clip& clip, std::size_t f, double* values, const double* previous) const;

  // All frames as rows, each continuous with the one before.
  std::vector<double> all_rows(const Clip& clip) const;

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

// A clip built from `frames` rows of channel values.
Clip clip_from_rows(const Skeleton& skeleton, double frame_time_s, const std::vector<double>& rows,
                    std::size_t frames);

}  // namespace mocarc::motion
