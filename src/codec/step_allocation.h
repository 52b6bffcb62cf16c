// Quantization steps from a tolerance: the worst-case error bound of the reference codec.
//
// Quantizing a channel to a multiple of its step errs by at most step/2. Changing the joints of a
// chain one at a time from the root down (descendants still original), a rotation error of e
// radians at joint a moves every point below it by at most e * reach(a), and a translation error
// vector moves them by its length. Summed along the chain of each point (triangle inequality):
//   err(p) <= sum_a [ (k_rot(a) * s_a/2 in radians) * reach(a) + sqrt(k_pos(a)) * t_a/2 ],
// since an Euler triple whose angles err by at most s/2 each is off by at most their sum.
// Every such term (a joint's rotation, a joint's translation) gets an equal share of the
// tolerance: T / L, with L the largest number of terms on any chain through that term, so that the
// shares along any one chain sum to at most T. Equal shares are the rate-optimal split when every
// term costs about the same bits per halving of its step (three channels each).
#pragma once

#include <vector>

#include "motion/clip.h"
#include "motion/skeleton.h"

namespace mocarc::codec {

struct ChannelSteps {
  // Per source channel (PoseChannels order): degrees for rotations, source units for positions.
  std::vector<double> step;
  // False for channels that move no measured point (a rotation with nothing at a distance below
  // it, or a rotation channel the pose ignores): their step is fixed, not scaled by rate control.
  std::vector<bool> scalable;
};

// The step given to rotation channels that move no measured point, in degrees.
inline constexpr double kFreeRotationStepDeg = 1.0;

// reach(a) per joint: the largest distance, over every frame of `clip`, from joint a to any point
// (joint or End Site) that a's rotation moves. For a clip without frames, the summed bone lengths
// of the rest pose (also a bound). With a shell distance s > 0 the measured points are the shell
// points (motion/shell.h), s further out, and a joint's rotation moves its own: reach(a) + s.
std::vector<double> rotation_reach(const motion::Skeleton& skeleton, const motion::Clip& clip,
                                   double shell_distance = 0.0);

// Steps that keep every point of every frame within `tolerance` (source units) of the original
// when every channel value errs by at most half its step (on the shell metric when
// `shell_distance` > 0).
ChannelSteps tolerance_steps(const motion::Skeleton& skeleton, const motion::Clip& clip,
                             double tolerance, double shell_distance = 0.0);

}  // namespace mocarc::codec
