#include "service/unit_detection.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "motion/kinematics.h"
#include "service/units.h"

namespace mocarc::service {

namespace {

// The root joint's own point is left out of every extent: in most skeletons it is the hips,
// inside the figure, but some (Bandai Namco's) have a root at the world's origin with the hips
// placed, as its child, where the capture began.

// The largest side of the points' axis-aligned bounding box.
double largest_extent(const Eigen::Vector3d* points, std::size_t count) {
  if (count == 0) return 0.0;
  Eigen::Vector3d low = points[0], high = points[0];
  for (std::size_t i = 1; i < count; ++i) {
    low = low.cwiseMin(points[i]);
    high = high.cwiseMax(points[i]);
  }
  const double extent = (high - low).maxCoeff();
  return std::isfinite(extent) ? extent : 0.0;
}

double rest_pose_extent(const motion::Skeleton& skeleton) {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> joint_position(skeleton.joints.size());
  for (std::size_t j = 0; j < skeleton.joints.size(); ++j) {
    const motion::Joint& joint = skeleton.joints[j];
    joint_position[j] =
        (joint.parent >= 0 ? joint_position[joint.parent] : Eigen::Vector3d::Zero()) + joint.offset;
    if (j > 0) points.push_back(joint_position[j]);
  }
  for (std::size_t j = 0; j < skeleton.joints.size(); ++j) {
    if (skeleton.joints[j].end_site)
      points.push_back(joint_position[j] + *skeleton.joints[j].end_site);
  }
  return largest_extent(points.data(), points.size());
}

double first_frames_extent(const motion::Skeleton& skeleton, const motion::Clip& clip) {
  const std::size_t frames = std::min(clip.frame_count, kSizeFrames);
  if (frames == 0) return 0.0;
  const motion::ForwardKinematics fk(skeleton);
  std::vector<Eigen::Vector3d> points(fk.point_count());
  std::vector<double> extents;
  for (std::size_t f = 0; f < frames; ++f) {
    fk.positions(clip, f, points.data());
    extents.push_back(largest_extent(points.data() + 1, points.size() - 1));
  }
  std::nth_element(extents.begin(), extents.begin() + extents.size() / 2, extents.end());
  return extents[extents.size() / 2];
}

}  // namespace

double skeleton_size(const motion::Skeleton& skeleton, const motion::Clip& clip) {
  return std::max(rest_pose_extent(skeleton), first_frames_extent(skeleton, clip));
}

UnitGuess units_for_size(double size) {
  UnitGuess guess;
  guess.size = size;
  if (!(size > 0.0) || !std::isfinite(size)) return guess;
  double best_distance = INFINITY;
  for (const char* unit : {"m", "cmu", "in", "cm", "mm"}) {
    const double cm = size * *centimetres_per_unit(unit);
    // Nearest on a log scale: a size twice too big is as far as one half too small.
    const double distance = std::abs(std::log(cm / kTypicalHumanCm));
    if (distance < best_distance) {
      best_distance = distance;
      guess.nearest = unit;
      guess.size_cm = cm;
    }
  }
  if (guess.size_cm >= kPlausibleHumanCm[0] && guess.size_cm <= kPlausibleHumanCm[1]) {
    guess.unit = guess.nearest;
  }
  return guess;
}

UnitGuess detect_units(const motion::Skeleton& skeleton, const motion::Clip& clip) {
  return units_for_size(skeleton_size(skeleton, clip));
}

}  // namespace mocarc::service
