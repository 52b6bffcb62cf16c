#include "motion/error_probe.h"

#include <algorithm>
#include <cmath>

#include "motion/shell.h"

namespace mocarc::motion {

namespace {

// Rounding allowance on the rigid-motion bound of within(): far above the few ulps that
// separate it from the exact figure, far below anything a step change moves.
constexpr double kBoundMargin = 1e-9;

}  // namespace

ErrorProbe::ErrorProbe(const Skeleton& skeleton, const ErrorMeter& original, const Clip& decoded)
    : original_(original),
      shell_(original.shell_distance()),
      decoded_(decoded),
      joints_(skeleton.joint_count()),
      points_(original.point_count()) {
  parent_.resize(joints_);
  offset_.resize(joints_);
  translated_slot_.assign(joints_, -1);
  end_site_point_.assign(joints_, -1);
  end_site_offset_.assign(joints_, Eigen::Vector3d::Zero());
  int slot = 0, end_sites = 0;
  for (int j = 0; j < joints_; ++j) {
    parent_[j] = skeleton.joints[j].parent;
    offset_[j] = skeleton.joints[j].offset;
    if (skeleton.has_translation(j)) translated_slot_[j] = slot++;
    if (skeleton.joints[j].end_site) {
      end_site_point_[j] = joints_ + end_sites++;
      end_site_offset_[j] = *skeleton.joints[j].end_site;
    }
  }
  const std::size_t frames = std::min(original.frame_count(), decoded.frame_count);
  decoded_.frame_count = frames;
  // The longest local translation of each joint over the frames.
  std::vector<double> bone(joints_, 0.0);
  for (int j = 0; j < joints_; ++j) {
    bone[j] = offset_[j].norm();
    if (translated_slot_[j] < 0) continue;
    for (std::size_t f = 0; f < frames; ++f) {
      bone[j] = std::max(bone[j], decoded_.frame_translations(f)[translated_slot_[j]].norm());
    }
  }
  // Parents precede children, so one ascending pass finds every joint's descendants. The chain
  // length from an ancestor a to d is cum(d) - cum(a), cum being the length from the root.
  subtree_.assign(joints_, {});
  subtree_points_.assign(joints_, {});
  in_subtree_.assign(joints_, std::vector<bool>(points_, false));
  reach_.assign(joints_, 0.0);
  std::vector<double> cum(joints_, 0.0);
  for (int d = 0; d < joints_; ++d) {
    if (parent_[d] >= 0) cum[d] = cum[parent_[d]] + bone[d];
    const int s = end_site_point_[d];
    const double tip = s >= 0 ? end_site_offset_[d].norm() : 0.0;
    for (int a = d; a >= 0; a = parent_[a]) {
      subtree_[a].push_back(d);
      subtree_points_[a].push_back(d);
      in_subtree_[a][d] = true;
      if (s >= 0) {
        subtree_points_[a].push_back(s);
        in_subtree_[a][s] = true;
      }
      reach_[a] = std::max(reach_[a], cum[d] - cum[a] + tip + shell_);
    }
  }
  global_rotation_.resize(frames * joints_);
  global_position_.resize(frames * joints_);
  error_.assign(frames * points_, 0.0);
  frame_max_.assign(frames, 0.0);
  point_max_.assign(points_, 0.0);
  rotation_.resize(joints_);
  position_.resize(joints_);
  point_error_.resize(points_);
  miss_frame_.assign(joints_, 0);
  for (std::size_t f = 0; f < frames; ++f) {
    for (int j = 0; j < joints_; ++j) {
      if (parent_[j] < 0) subtree_frame(j, f, decoded_.frame_rotations(f)[j]);
    }
    std::copy(rotation_.begin(), rotation_.end(), global_rotation_.begin() + f * joints_);
    std::copy(position_.begin(), position_.end(), global_position_.begin() + f * joints_);
    std::copy(point_error_.begin(), point_error_.end(), error_.begin() + f * points_);
    for (int p = 0; p < points_; ++p) {
      point_max_[p] = std::max(point_max_[p], point_error_[p]);
      frame_max_[f] = std::max(frame_max_[f], point_error_[p]);
    }
  }
}

double ErrorProbe::max_err() const {
  double m = 0.0;
  for (double e : point_max_) m = std::max(m, e);
  return m;
}

// The same operations in the same order as ForwardKinematics, so that the figures match
// ErrorMeter's to the last bit.
double ErrorProbe::subtree_frame(int joint, std::size_t f, const Eigen::Quaterniond& rotation,
                                 double stop_above, const Eigen::Vector3d* translation,
                                 const Eigen::Quaterniond* locals) const {
  const Eigen::Quaterniond* local = locals != nullptr ? locals : decoded_.frame_rotations(f);
  const Eigen::Vector3d* translations = decoded_.frame_translations(f);
  const Eigen::Quaterniond* cached_rotation = global_rotation_.data() + f * joints_;
  const Eigen::Vector3d* cached_position = global_position_.data() + f * joints_;
  double worst = 0.0;
  for (int d : subtree_[joint]) {
    const Eigen::Vector3d& t = d == joint && translation != nullptr ? *translation
                               : translated_slot_[d] >= 0 ? translations[translated_slot_[d]]
                                                          : offset_[d];
    const Eigen::Quaterniond& r = d == joint ? rotation : local[d];
    const int p = parent_[d];
    if (p < 0) {
      rotation_[d] = r;
      position_[d] = t;
    } else {
      const bool fresh = d != joint;  // a parent inside the subtree was just recomputed
      const Eigen::Quaterniond& parent_rotation = fresh ? rotation_[p] : cached_rotation[p];
      const Eigen::Vector3d& parent_position = fresh ? position_[p] : cached_position[p];
      rotation_[d] = parent_rotation * r;
      position_[d] = parent_position + parent_rotation * t;
    }
    const double e = point_error(f, d, position_[d], rotation_[d]);
    point_error_[d] = e;
    worst = std::max(worst, e);
    if (const int s = end_site_point_[d]; s >= 0) {
      const Eigen::Vector3d end = position_[d] + rotation_[d] * end_site_offset_[d];
      const double es = point_error(f, s, end, rotation_[d]);
      point_error_[s] = es;
      worst = std::max(worst, es);
    }
    if (worst > stop_above) return worst;
  }
  return worst;
}

double ErrorProbe::point_error(std::size_t f, int p, const Eigen::Vector3d& position,
                               const Eigen::Quaterniond& rotation) const {
  if (shell_ > 0.0) return shell_error(original_.shell_points(f, p), position, rotation, shell_);
  return std::sqrt((original_.position(f, p) - position).squaredNorm());
}

double ErrorProbe::subtree_error(int joint, std::size_t f) const {
  double worst = 0.0;
  for (int p : subtree_points_[joint]) worst = std::max(worst, error_[f * points_ + p]);
  return worst;
}

bool ErrorProbe::surely_within(int joint, std::size_t f, const Eigen::Quaterniond& rotation,
                               double limit) const {
  // The change turns the subtree rigidly about the joint by the rotation r' r^-1, which moves a
  // point at distance x from the joint by at most 2 |vec(r' r^-1)| x (the chord): where the
  // frame's errors plus that stay within, no forward kinematics is needed.
  const Eigen::Quaterniond change = rotation * decoded_.frame_rotations(f)[joint].conjugate();
  const double moved = 2.0 * change.vec().norm() * reach_[joint] * (1.0 + kBoundMargin);
  const double room = limit * (1.0 - kBoundMargin);
  return frame_max_[f] + moved <= room || subtree_error(joint, f) + moved <= room;
}

bool ErrorProbe::surely_within_subtree(int joint, std::size_t f, const Eigen::Quaterniond* locals,
                                       double limit) const {
  // A point below the joint is the joint's position plus bone vectors (and its shell or End Site
  // offset) each turned by a global rotation of the subtree: each moves by at most that
  // rotation's chord times its length.
  const Eigen::Quaterniond* cached = global_rotation_.data() + f * joints_;
  double chord = 0.0;
  for (int d : subtree_[joint]) {
    const int p = parent_[d];
    rotation_[d] = p < 0 ? locals[d] : (d == joint ? cached[p] : rotation_[p]) * locals[d];
    chord = std::max(chord, 2.0 * (rotation_[d] * cached[d].conjugate()).vec().norm());
  }
  const double moved = chord * reach_[joint] * (1.0 + kBoundMargin);
  const double room = limit * (1.0 - kBoundMargin);
  return frame_max_[f] + moved <= room || subtree_error(joint, f) + moved <= room;
}

bool ErrorProbe::within(int joint, std::span<const Eigen::Quaterniond> rotations,
                        double limit) const {
  if (joint < 0 || joint >= joints_ || rotations.size() < decoded_.frame_count) return false;
  for (int p = 0; p < points_; ++p) {
    if (!in_subtree_[joint][p] && point_max_[p] > limit) return false;
  }
  // From the frame where this joint's last miss was: misses tend to recur there.
  const std::size_t frames = decoded_.frame_count;
  const std::size_t start = miss_frame_[joint];
  for (std::size_t i = 0; i < frames; ++i) {
    const std::size_t f = start + i < frames ? start + i : start + i - frames;
    if (surely_within(joint, f, rotations[f], limit)) continue;
    if (!(subtree_frame(joint, f, rotations[f], limit) <= limit)) {
      miss_frame_[joint] = f;
      return false;
    }
  }
  return true;
}

void ErrorProbe::set(int joint, std::span<const Eigen::Quaterniond> rotations) {
  if (joint < 0 || joint >= joints_ || rotations.size() < decoded_.frame_count) return;
  for (int p : subtree_points_[joint]) point_max_[p] = 0.0;
  for (std::size_t f = 0; f < decoded_.frame_count; ++f) {
    decoded_.frame_rotations(f)[joint] = rotations[f];
    subtree_frame(joint, f, rotations[f]);
    store_frame(joint, f);
  }
}

bool ErrorProbe::within_subtree(int joint, std::span<const Eigen::Quaterniond> locals,
                                double limit) const {
  const std::size_t frames = decoded_.frame_count;
  const auto J = static_cast<std::size_t>(joints_);
  if (joint < 0 || joint >= joints_ || locals.size() < frames * J) return false;
  for (int p = 0; p < points_; ++p) {
    if (!in_subtree_[joint][p] && point_max_[p] > limit) return false;
  }
  const std::size_t start = miss_frame_[joint];
  for (std::size_t i = 0; i < frames; ++i) {
    const std::size_t f = start + i < frames ? start + i : start + i - frames;
    const Eigen::Quaterniond* local = locals.data() + f * J;
    if (surely_within_subtree(joint, f, local, limit)) continue;
    if (!(subtree_frame(joint, f, local[joint], limit, nullptr, local) <= limit)) {
      miss_frame_[joint] = f;
      return false;
    }
  }
  return true;
}

void ErrorProbe::set_subtree(int joint, std::span<const Eigen::Quaterniond> locals) {
  const auto J = static_cast<std::size_t>(joints_);
  if (joint < 0 || joint >= joints_ || locals.size() < decoded_.frame_count * J) return;
  for (int p : subtree_points_[joint]) point_max_[p] = 0.0;
  for (std::size_t f = 0; f < decoded_.frame_count; ++f) {
    const Eigen::Quaterniond* local = locals.data() + f * J;
    for (int d : subtree_[joint]) decoded_.frame_rotations(f)[d] = local[d];
    subtree_frame(joint, f, local[joint]);
    store_frame(joint, f);
  }
}

bool ErrorProbe::frame_within(int joint, std::size_t f, const Eigen::Quaterniond& rotation,
                              double limit) const {
  if (joint < 0 || joint >= joints_ || f >= decoded_.frame_count) return false;
  if (frame_max_[f] > limit && outside_error(joint, f) > limit) return false;
  if (surely_within(joint, f, rotation, limit)) return true;
  return subtree_frame(joint, f, rotation, limit) <= limit;
}

double ErrorProbe::outside_error(int joint, std::size_t f) const {
  const double* errors = error_.data() + f * points_;
  double worst = 0.0;
  for (int p = 0; p < points_; ++p) {
    if (!in_subtree_[joint][p]) worst = std::max(worst, errors[p]);
  }
  return worst;
}

void ErrorProbe::set_frame(int joint, std::size_t f, const Eigen::Quaterniond& rotation) {
  if (joint < 0 || joint >= joints_ || f >= decoded_.frame_count) return;
  decoded_.frame_rotations(f)[joint] = rotation;
  subtree_frame(joint, f, rotation);
  // point_max_ only grows here: a point's maximum over the other frames is not known, so a
  // lower error on this frame leaves it as it was (an upper bound, which within() allows).
  store_frame(joint, f);
}

double ErrorProbe::frame_error(int joint, std::size_t f, const Eigen::Quaterniond& rotation) const {
  if (joint < 0 || joint >= joints_ || f >= decoded_.frame_count)
    return std::numeric_limits<double>::infinity();
  return std::max(outside_error(joint, f), subtree_frame(joint, f, rotation));
}

double ErrorProbe::frame_error_with(int joint, std::size_t f,
                                    const Eigen::Quaterniond* locals) const {
  if (joint < 0 || joint >= joints_ || f >= decoded_.frame_count)
    return std::numeric_limits<double>::infinity();
  return std::max(outside_error(joint, f),
                  subtree_frame(joint, f, locals[joint], std::numeric_limits<double>::infinity(),
                                nullptr, locals));
}

bool ErrorProbe::frame_within_with(int joint, std::size_t f, const Eigen::Quaterniond* locals,
                                   double limit) const {
  if (joint < 0 || joint >= joints_ || f >= decoded_.frame_count) return false;
  if (frame_max_[f] > limit && outside_error(joint, f) > limit) return false;
  if (surely_within_subtree(joint, f, locals, limit)) return true;
  return subtree_frame(joint, f, locals[joint], limit, nullptr, locals) <= limit;
}

double ErrorProbe::set_frame_subtree(int joint, std::size_t f, const Eigen::Quaterniond* locals) {
  if (joint < 0 || joint >= joints_ || f >= decoded_.frame_count)
    return std::numeric_limits<double>::infinity();
  for (int d : subtree_[joint]) decoded_.frame_rotations(f)[d] = locals[d];
  subtree_frame(joint, f, locals[joint], std::numeric_limits<double>::infinity(), nullptr, locals);
  store_frame(joint, f);  // as in set_frame: point_max_ only grows
  return frame_max_[f];
}

double ErrorProbe::set_frame_rotations(std::size_t f, std::span<const int> joints,
                                       std::span<const Eigen::Quaterniond> rotations) {
  if (f >= decoded_.frame_count || joints.size() != rotations.size())
    return std::numeric_limits<double>::infinity();
  Eigen::Quaterniond* local = decoded_.frame_rotations(f);
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i] >= 0 && joints[i] < joints_) local[joints[i]] = rotations[i];
  }
  for (int j = 0; j < joints_; ++j) {
    if (parent_[j] >= 0) continue;
    subtree_frame(j, f, local[j]);
    store_frame(j, f);
  }
  return frame_max_[f];
}

bool ErrorProbe::translated_root(int joint, std::size_t f) const {
  return joint >= 0 && joint < joints_ && f < decoded_.frame_count && parent_[joint] < 0 &&
         translated_slot_[joint] >= 0;
}

double ErrorProbe::frame_error_with_translation(int joint, std::size_t f,
                                                const Eigen::Vector3d& translation) const {
  if (!translated_root(joint, f)) return std::numeric_limits<double>::infinity();
  const Eigen::Quaterniond& rotation = decoded_.frame_rotations(f)[joint];
  return std::max(
      outside_error(joint, f),
      subtree_frame(joint, f, rotation, std::numeric_limits<double>::infinity(), &translation));
}

double ErrorProbe::set_frame_translation(int joint, std::size_t f,
                                         const Eigen::Vector3d& translation) {
  if (!translated_root(joint, f)) return std::numeric_limits<double>::infinity();
  decoded_.frame_translations(f)[translated_slot_[joint]] = translation;
  subtree_frame(joint, f, decoded_.frame_rotations(f)[joint]);
  store_frame(joint, f);  // as in set_frame: point_max_ only grows
  return frame_max_[f];
}

void ErrorProbe::store_frame(int joint, std::size_t f) {
  for (int d : subtree_[joint]) {
    global_rotation_[f * joints_ + d] = rotation_[d];
    global_position_[f * joints_ + d] = position_[d];
  }
  double* errors = error_.data() + f * points_;
  for (int p : subtree_points_[joint]) {
    errors[p] = point_error_[p];
    point_max_[p] = std::max(point_max_[p], errors[p]);
  }
  frame_max_[f] = *std::max_element(errors, errors + points_);
}

}  // namespace mocarc::motion
