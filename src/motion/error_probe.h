// The max_err of a decoded clip when the local rotations of one joint change (or of a joint and
// those below it), computed over that joint's subtree only: what lets an encoder raise each joint's
// quantisation step on its own while every frame stays within a tolerance
// (codec/pga/step_refinement.cpp, docs/codec.md). A point's error is on the meter's metric: its
// position, or with a shell distance its shell points (motion/shell.h), as the meter's
// metric_max_err.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <limits>
#include <span>
#include <vector>

#include "motion/clip.h"
#include "motion/metrics.h"
#include "motion/skeleton.h"

namespace mocarc::motion {

class ErrorProbe {
 public:
  // `original` measures the source; `decoded` (same skeleton and frame count) is the start.
  ErrorProbe(const Skeleton& skeleton, const ErrorMeter& original, const Clip& decoded);

  // Max over every point and frame of the distance from the original, as ErrorMeter measures it
  // (an upper bound of it once the frame setters below have lowered an error).
  double max_err() const;
  // Whether every point stays within `limit` on every frame when joint `joint` has `rotations`
  // (one local rotation per frame) in place of its current ones. Stops at the first miss.
  bool within(int joint, std::span<const Eigen::Quaterniond> rotations, double limit) const;
  // Makes `rotations` joint `joint`'s current ones.
  void set(int joint, std::span<const Eigen::Quaterniond> rotations);
  // The same when every joint below `joint` may change too (as under an encoder that codes each
  // joint under its parent as decoded): `locals` holds every frame's local rotations
  // (frame-major, one per joint), of which those of joint's subtree are read.
  bool within_subtree(int joint, std::span<const Eigen::Quaterniond> locals, double limit) const;
  void set_subtree(int joint, std::span<const Eigen::Quaterniond> locals);

  // The same for one frame: whether every point of frame f stays within `limit` when joint
  // `joint` has `rotation` there, and making it so.
  bool frame_within(int joint, std::size_t f, const Eigen::Quaterniond& rotation,
                    double limit) const;
  void set_frame(int joint, std::size_t f, const Eigen::Quaterniond& rotation);
  // The largest error of frame f when joint `joint` has `rotation` there.
  double frame_error(int joint, std::size_t f, const Eigen::Quaterniond& rotation) const;
  // The same when the joints of joint's subtree have `locals` (frame f's local rotations, one
  // per joint) there, and making it so (returning that error).
  double frame_error_with(int joint, std::size_t f, const Eigen::Quaterniond* locals) const;
  bool frame_within_with(int joint, std::size_t f, const Eigen::Quaterniond* locals,
                         double limit) const;
  double set_frame_subtree(int joint, std::size_t f, const Eigen::Quaterniond* locals);
  // Gives `joints` the rotations `rotations` on frame f; returns the frame's largest error.
  double set_frame_rotations(std::size_t f, std::span<const int> joints,
                             std::span<const Eigen::Quaterniond> rotations);

  // The same for the translation of a root joint (no parent) that has a translation slot:
  // frame f's largest error with `translation` there, and making it so (returning that error).
  // Infinite for a joint that is not such a root.
  double frame_error_with_translation(int joint, std::size_t f,
                                      const Eigen::Vector3d& translation) const;
  double set_frame_translation(int joint, std::size_t f, const Eigen::Vector3d& translation);

  // The largest error of frame f as it now is.
  double frame_max_err(std::size_t f) const {
    return f < frame_max_.size() ? frame_max_[f] : std::numeric_limits<double>::infinity();
  }

  const Clip& decoded() const { return decoded_; }

 private:
  // Recomputes the subtree of `joint` on frame f from the cached parent into the scratch
  // arrays; returns the largest error of the subtree's points, or, as soon as one exceeds
  // `stop_above`, that error (the scratch then holds part of the frame).
  // `translation`, when given, stands for joint's own.
  // `locals`, when given, holds the frame's local rotations of the joints below `joint`.
  double subtree_frame(int joint, std::size_t f, const Eigen::Quaterniond& rotation,
                       double stop_above = std::numeric_limits<double>::infinity(),
                       const Eigen::Vector3d* translation = nullptr,
                       const Eigen::Quaterniond* locals = nullptr) const;
  bool translated_root(int joint, std::size_t f) const;
  // Largest current error on frame f among the points of joint's subtree, and among the others.
  double subtree_error(int joint, std::size_t f) const;
  double outside_error(int joint, std::size_t f) const;
  // Whether frame f needs no forward kinematics to stay within `limit` with `rotation` at
  // `joint`: the rigid-motion bound of within().
  bool surely_within(int joint, std::size_t f, const Eigen::Quaterniond& rotation,
                     double limit) const;
  // The same bound when every joint of joint's subtree may change (`locals`, the frame's): the
  // largest chord of a change of global rotation among them, times joint's reach. Leaves the
  // subtree's global rotations in the scratch.
  bool surely_within_subtree(int joint, std::size_t f, const Eigen::Quaterniond* locals,
                             double limit) const;
  // Stores the scratch arrays of subtree_frame(joint, f, ...) as frame f's state.
  void store_frame(int joint, std::size_t f);

  // Point p's error on frame f at `position` turned by `rotation`, on the meter's metric.
  double point_error(std::size_t f, int p, const Eigen::Vector3d& position,
                     const Eigen::Quaterniond& rotation) const;

  const ErrorMeter& original_;
  double shell_ = 0.0;
  Clip decoded_;
  int joints_ = 0;
  int points_ = 0;
  std::vector<int> parent_;
  std::vector<Eigen::Vector3d> offset_;
  std::vector<int> translated_slot_;
  std::vector<int> end_site_point_;  // per joint: its End Site's point index, or -1
  std::vector<Eigen::Vector3d> end_site_offset_;
  std::vector<std::vector<int>> subtree_;  // per joint: itself and its descendants, ascending
  std::vector<std::vector<int>> subtree_points_;  // per joint: the points those move
  std::vector<std::vector<bool>> in_subtree_;     // per joint, per point
  // Per joint: an upper bound on the distance from the joint to any point below it on any
  // frame (bone lengths summed along each chain, with the longest decoded translations, plus
  // the shell distance).
  std::vector<double> reach_;
  std::vector<Eigen::Quaterniond> global_rotation_;  // frame-major, per joint
  std::vector<Eigen::Vector3d> global_position_;     // frame-major, per joint
  std::vector<double> error_;                        // frame-major, per point
  std::vector<double> frame_max_;                    // per frame: its largest error
  std::vector<double> point_max_;                    // per point: its largest error over frames
  // Scratch for one frame.
  mutable std::vector<Eigen::Quaterniond> rotation_;
  mutable std::vector<Eigen::Vector3d> position_;
  mutable std::vector<double> point_error_;
  mutable std::vector<std::size_t> miss_frame_;  // per joint: the frame of within()'s last miss
};

}  // namespace mocarc::motion
