// Frames from a block's decoded signals: shared by the decoder and by the encoder's closed loop,
// so both see the same numbers.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <optional>
#include <vector>

#include "codec/pga/layout.h"
#include "codec/pga/params.h"
#include "math/ik.h"
#include "motion/clip.h"
#include "motion/skeleton.h"

namespace mocarc::codec::pga {

// The decoded content of one block, before assembly into frames.
struct BlockSignals {
  Eigen::MatrixXd root_position;                  // 3 x n
  std::vector<Eigen::Quaterniond> root_rotation;  // n
  Eigen::MatrixXd coefficients;                   // k x n (kCoefficients)
  Eigen::MatrixXd targets;                        // 3m x n (kIk)
  Eigen::MatrixXd translations;                   // 3 x moving x n, normalised back to units
  Eigen::MatrixXd residuals;                      // 3 governed x n, radians
};

// Frames [0, n) of a block from its signals; writes into `clip` at `first`.
struct Assembler {
  const motion::Skeleton& skeleton;
  const SkeletonLayout& layout;
  const Params& params;
  std::optional<math::IkProblem> ik;

  Assembler(const motion::Skeleton& s, const SkeletonLayout& l, const Params& p);

  // Base pose (no residuals) of block frames.
  void base(const BlockSignals& s, std::size_t n, motion::Clip& clip, std::size_t first) const;

  void add_residuals(const BlockSignals& s, std::size_t n, motion::Clip& clip,
                     std::size_t first) const;

  // Joints with 1 or 2 rotation channels can only show rotations of that form: project there,
  // so that what is measured is what a BVH export holds.
  void project_subsets(std::size_t n, motion::Clip& clip, std::size_t first) const;

  static Eigen::Quaterniond expressible(const motion::RotationOrder& order,
                                        const Eigen::Quaterniond& q);
};

}  // namespace mocarc::codec::pga
