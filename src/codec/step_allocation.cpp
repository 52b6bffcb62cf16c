#include "codec/step_allocation.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "motion/kinematics.h"

namespace mocarc::codec {

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// A measured point: joint j (index j) or the End Site of a joint (index joint_count + e).
struct Point {
  int joint = 0;          // the joint the point is attached to
  bool end_site = false;  // an End Site moves with its joint's rotation; a joint does not
};

std::vector<Point> measured_points(const motion::Skeleton& skeleton) {
  std::vector<Point> points;
  for (int j = 0; j < skeleton.joint_count(); ++j) points.push_back({j, false});
  for (int j = 0; j < skeleton.joint_count(); ++j) {
    if (skeleton.joints[j].end_site) points.push_back({j, true});
  }
  return points;
}

// The first joint up the chain whose rotation moves the point.
int first_rotating_ancestor(const motion::Skeleton& skeleton, const Point& p) {
  return p.end_site ? p.joint : skeleton.joints[p.joint].parent;
}

int rotation_channel_count(const motion::Skeleton& skeleton, int joint) {
  return skeleton.rotation_order(joint).count;
}

int position_channel_count(const motion::Skeleton& skeleton, int joint) {
  int n = 0;
  for (motion::ChannelType c : skeleton.joints[joint].channels) n += motion::is_rotation(c) ? 0 : 1;
  return n;
}

// reach(a) on joint and End Site positions (rotation_reach without a shell).
std::vector<double> joint_reach(const motion::Skeleton& skeleton, const motion::Clip& clip) {
  const int joints = skeleton.joint_count();
  const std::vector<Point> points = measured_points(skeleton);
  std::vector<double> reach(joints, 0.0);
  if (clip.frame_count == 0) {
    for (const Point& p : points) {
      double length = p.end_site ? skeleton.joints[p.joint].end_site->norm() : 0.0;
      int child = p.end_site ? -1 : p.joint;
      for (int a = first_rotating_ancestor(skeleton, p); a >= 0; a = skeleton.joints[a].parent) {
        if (child >= 0) length += skeleton.joints[child].offset.norm();
        reach[a] = std::max(reach[a], length);
        child = a;
      }
    }
    return reach;
  }
  const motion::ForwardKinematics fk(skeleton);
  std::vector<Eigen::Vector3d> x(fk.point_count());
  for (std::size_t f = 0; f < clip.frame_count; ++f) {
    fk.positions(clip, f, x.data());
    for (std::size_t i = 0; i < points.size(); ++i) {
      for (int a = first_rotating_ancestor(skeleton, points[i]); a >= 0;
           a = skeleton.joints[a].parent) {
        reach[a] = std::max(reach[a], (x[i] - x[a]).norm());
      }
    }
  }
  return reach;
}

}  // namespace

std::vector<double> rotation_reach(const motion::Skeleton& skeleton, const motion::Clip& clip,
                                   double shell_distance) {
  std::vector<double> reach = joint_reach(skeleton, clip);
  if (shell_distance > 0.0) {
    for (double& r : reach) r += shell_distance;
  }
  return reach;
}

ChannelSteps tolerance_steps(const motion::Skeleton& skeleton, const motion::Clip& clip,
                             double tolerance, double shell_distance) {
  const int joints = skeleton.joint_count();
  const std::vector<double> reach = rotation_reach(skeleton, clip, shell_distance);
  // On the shell metric a joint's rotation moves its own (shell) points too.
  const bool shell = shell_distance > 0.0;
  const std::vector<Point> points = measured_points(skeleton);

  // Terms of the bound: a joint's rotation (when it moves something) and its translation.
  std::vector<bool> rotation_term(joints), translation_term(joints);
  for (int a = 0; a < joints; ++a) {
    rotation_term[a] = rotation_channel_count(skeleton, a) > 0 && reach[a] > 0.0;
    translation_term[a] = position_channel_count(skeleton, a) > 0;
  }
  // L per term: the most terms on the chain of any point the term moves.
  std::vector<int> rotation_chain(joints, 0), translation_chain(joints, 0);
  for (const Point& p : points) {
    int terms = 0;
    for (int a = p.joint; a >= 0; a = skeleton.joints[a].parent) {
      terms += translation_term[a] ? 1 : 0;
      if (rotation_term[a] && (shell || a != p.joint || p.end_site)) ++terms;
    }
    for (int a = p.joint; a >= 0; a = skeleton.joints[a].parent) {
      translation_chain[a] = std::max(translation_chain[a], terms);
      if (shell || a != p.joint || p.end_site)
        rotation_chain[a] = std::max(rotation_chain[a], terms);
    }
  }

  ChannelSteps steps;
  steps.step.assign(skeleton.channel_count(), kFreeRotationStepDeg);
  steps.scalable.assign(skeleton.channel_count(), false);
  int channel = 0;
  for (int a = 0; a < joints; ++a) {
    const int k_rot = rotation_channel_count(skeleton, a);
    const int k_pos = position_channel_count(skeleton, a);
    int rotations_seen = 0;
    for (motion::ChannelType c : skeleton.joints[a].channels) {
      if (motion::is_rotation(c)) {
        // The pose uses the first three rotation channels only (Skeleton::rotation_order).
        if (rotation_term[a] && rotations_seen++ < 3) {
          const double share = tolerance / rotation_chain[a];
          steps.step[channel] = 2.0 * share / (k_rot * reach[a]) * kRadToDeg;
          steps.scalable[channel] = true;
        }
      } else {
        const double share = tolerance / translation_chain[a];
        steps.step[channel] = 2.0 * share / std::sqrt(static_cast<double>(k_pos));
        steps.scalable[channel] = true;
      }
      ++channel;
    }
  }
  return steps;
}

}  // namespace mocarc::codec
