// Synthetic motion for the search tests: a symmetric humanoid (Y up, facing +Z, its left at +X),
// a walk and a left-hand wave, and exact transforms of a clip: moved (turned about the vertical
// and shifted) and mirrored (reflected through the body's mid plane, left and right swapped: a
// left-hand wave becomes a right-hand one).
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "motion/clip.h"
#include "motion/skeleton.h"

namespace mocarc::test {

inline motion::Skeleton synthetic_humanoid() {
  using C = motion::ChannelType;
  const std::vector<C> rot = {C::kZrotation, C::kXrotation, C::kYrotation};
  const std::vector<C> root = {C::kXposition, C::kYposition, C::kZposition,
                               C::kZrotation, C::kXrotation, C::kYrotation};
  motion::Skeleton s;
  auto add = [&](const std::string& name, int parent, Eigen::Vector3d offset, bool end = false) {
    s.joints.push_back(
        {name, parent, offset, parent < 0 ? root : rot,
         end ? std::optional<Eigen::Vector3d>(Eigen::Vector3d(0, 5, 0)) : std::nullopt});
    return static_cast<int>(s.joints.size()) - 1;
  };
  const int hips = add("Hips", -1, {0, 0, 0});
  for (int side = 0; side < 2; ++side) {
    const double x = side == 0 ? 10 : -10;
    const std::string n = side == 0 ? "Left" : "Right";
    const int up = add(n + "UpLeg", hips, {x, 0, 0});
    const int leg = add(n + "Leg", up, {0, -45, 0});
    add(n + "Foot", leg, {0, -45, 0}, true);
  }
  const int spine = add("Spine", hips, {0, 20, 0});
  const int neck = add("Neck", spine, {0, 30, 0});
  add("Head", neck, {0, 10, 0}, true);
  for (int side = 0; side < 2; ++side) {
    const double x = side == 0 ? 15 : -15;
    const std::string n = side == 0 ? "Left" : "Right";
    const int arm = add(n + "Arm", neck, {x, 0, 0});
    const int fore = add(n + "ForeArm", arm, {x * 25 / 15, 0, 0});
    add(n + "Hand", fore, {x * 25 / 15, 0, 0}, true);
  }
  return s;
}

inline Eigen::Quaterniond axis_angle(double degrees, const Eigen::Vector3d& axis) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(degrees * M_PI / 180.0, axis));
}

// `seconds` of a walk along +Z at 30 fps; `speed` > 1 performs it faster.
inline motion::Clip synthetic_walk(const motion::Skeleton& s, double seconds, double speed = 1.0) {
  motion::Clip c;
  c.frame_time_s = 1.0 / 30.0;
  c.joint_count = s.joint_count();
  c.translated_joints = s.translated_joints();
  c.resize(static_cast<std::size_t>(seconds * 30));
  for (std::size_t f = 0; f < c.frame_count; ++f) {
    const double t = static_cast<double>(f) * c.frame_time_s * speed;
    const double phase = 2 * M_PI * t;  // one stride a second
    c.frame_translations(f)[0] = Eigen::Vector3d(0, 92, 120 * t);
    Eigen::Quaterniond* r = c.frame_rotations(f);
    r[s.find("LeftUpLeg")] = axis_angle(30 * std::sin(phase), Eigen::Vector3d::UnitX());
    r[s.find("RightUpLeg")] = axis_angle(-30 * std::sin(phase), Eigen::Vector3d::UnitX());
    r[s.find("LeftLeg")] = axis_angle(20 + 20 * std::cos(phase), Eigen::Vector3d::UnitX());
    r[s.find("RightLeg")] = axis_angle(20 - 20 * std::cos(phase), Eigen::Vector3d::UnitX());
    r[s.find("LeftArm")] = axis_angle(-70, Eigen::Vector3d::UnitZ()) *
                           axis_angle(-25 * std::sin(phase), Eigen::Vector3d::UnitX());
    r[s.find("RightArm")] = axis_angle(70, Eigen::Vector3d::UnitZ()) *
                            axis_angle(25 * std::sin(phase), Eigen::Vector3d::UnitX());
  }
  return c;
}

// `seconds` of standing and waving the left hand above the head, at 30 fps.
inline motion::Clip synthetic_wave(const motion::Skeleton& s, double seconds, double speed = 1.0) {
  motion::Clip c;
  c.frame_time_s = 1.0 / 30.0;
  c.joint_count = s.joint_count();
  c.translated_joints = s.translated_joints();
  c.resize(static_cast<std::size_t>(seconds * 30));
  for (std::size_t f = 0; f < c.frame_count; ++f) {
    const double t = static_cast<double>(f) * c.frame_time_s * speed;
    c.frame_translations(f)[0] = Eigen::Vector3d(0, 92, 0);
    Eigen::Quaterniond* r = c.frame_rotations(f);
    r[s.find("LeftArm")] = axis_angle(60, Eigen::Vector3d::UnitZ());
    r[s.find("LeftForeArm")] =
        axis_angle(30 + 35 * std::sin(2 * M_PI * 1.5 * t), Eigen::Vector3d::UnitZ());
    r[s.find("RightArm")] = axis_angle(70, Eigen::Vector3d::UnitZ());
  }
  return c;
}

// The clip turned by `degrees` about the vertical and shifted by `shift`.
inline motion::Clip moved(const motion::Clip& clip, double degrees, const Eigen::Vector3d& shift) {
  motion::Clip c = clip;
  const Eigen::Quaterniond turn = axis_angle(degrees, Eigen::Vector3d::UnitY());
  for (std::size_t f = 0; f < c.frame_count; ++f) {
    c.frame_rotations(f)[0] = turn * c.frame_rotations(f)[0];
    c.frame_translations(f)[0] = turn * c.frame_translations(f)[0] + shift;
  }
  return c;
}

// The clip reflected through the plane x = 0 with left and right joints swapped (the skeleton
// is symmetric): a reflected rotation (w, x, y, z) -> (w, x, -y, -z).
inline motion::Clip mirrored(const motion::Skeleton& s, const motion::Clip& clip) {
  motion::Clip c = clip;
  auto partner = [&](int j) {
    std::string n = s.joints[j].name;
    if (n.rfind("Left", 0) == 0) return s.find("Right" + n.substr(4));
    if (n.rfind("Right", 0) == 0) return s.find("Left" + n.substr(5));
    return j;
  };
  for (std::size_t f = 0; f < c.frame_count; ++f) {
    for (int j = 0; j < s.joint_count(); ++j) {
      const Eigen::Quaterniond q = clip.frame_rotations(f)[j];
      c.frame_rotations(f)[partner(j)] = Eigen::Quaterniond(q.w(), q.x(), -q.y(), -q.z());
    }
    const Eigen::Vector3d t = clip.frame_translations(f)[0];
    c.frame_translations(f)[0] = Eigen::Vector3d(-t.x(), t.y(), t.z());
  }
  return c;
}

}  // namespace mocarc::test
