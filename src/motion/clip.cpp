#include "motion/clip.h"

namespace mocarc::motion {

void Clip::resize(std::size_t frames) {
  frame_count = frames;
  rotations.assign(frames * joint_count, Eigen::Quaterniond::Identity());
  translations.assign(frames * translated_joints.size(), Eigen::Vector3d::Zero());
}

Clip Clip::slice(std::size_t first, std::size_t count) const {
  Clip out;
  out.frame_time_s = frame_time_s;
  out.joint_count = joint_count;
  out.translated_joints = translated_joints;
  out.frame_count = count;
  const std::size_t t = translated_joints.size();
  out.rotations.assign(rotations.begin() + first * joint_count,
                       rotations.begin() + (first + count) * joint_count);
  out.translations.assign(translations.begin() + first * t,
                          translations.begin() + (first + count) * t);
  out.euler_anchors = anchors_of_range(euler_anchors, joint_count, first, count);
  return out;
}

void Clip::append(const Clip& other, std::size_t first, std::size_t count) {
  const std::size_t t = translated_joints.size();
  rotations.insert(rotations.end(), other.rotations.begin() + first * joint_count,
                   other.rotations.begin() + (first + count) * joint_count);
  translations.insert(translations.end(), other.translations.begin() + first * t,
                      other.translations.begin() + (first + count) * t);
  append_anchors(euler_anchors, frame_count,
                 anchors_of_range(other.euler_anchors, joint_count, first, count), joint_count);
  frame_count += count;
}

}  // namespace mocarc::motion
