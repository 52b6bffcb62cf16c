#include "motion/pose_channels.h"

#include <numbers>

#include "motion/euler.h"

namespace mocarc::motion {

namespace {
constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
}  // namespace

PoseChannels::PoseChannels(const Skeleton& skeleton) : skeleton_(skeleton) {
  layout_.resize(skeleton.joints.size());
  int next = 0;
  int translated = 0;
  for (int j = 0; j < skeleton.joint_count(); ++j) {
    JointLayout& l = layout_[j];
    l.first_channel = next;
    l.order = skeleton.rotation_order(j);
    int rotation_slot = 0;
    for (ChannelType c : skeleton.joints[j].channels) {
      if (is_rotation(c)) {
        if (rotation_slot < 3) l.rotation_channel[rotation_slot++] = next;
      } else {
        l.position_channel[channel_axis(c)] = next;
      }
      ++next;
    }
    if (skeleton.has_translation(j)) l.translated_slot = translated++;
  }
  channel_count_ = next;
}

void PoseChannels::to_clip(const double* values, Clip& clip, std::size_t f) const {
  Eigen::Quaterniond* rotations = clip.frame_rotations(f);
  Eigen::Vector3d* translations = clip.frame_translations(f);
  for (std::size_t j = 0; j < layout_.size(); ++j) {
    const JointLayout& l = layout_[j];
    double angles[3];
    for (int s = 0; s < l.order.count; ++s) angles[s] = values[l.rotation_channel[s]] * kDegToRad;
    rotations[j] = euler_to_quaternion(l.order, angles);
    if (l.translated_slot >= 0) {
      Eigen::Vector3d t = skeleton_.joints[j].offset;
      for (int a = 0; a < 3; ++a) {
        if (l.position_channel[a] >= 0) t[a] = values[l.position_channel[a]];
      }
      translations[l.translated_slot] = t;
    }
  }
}

void PoseChannels::from_clip(const Clip& clip, std::size_t f, double* values,
                             const double* previous) const {
  const Eigen::Quaterniond* rotations = clip.frame_rotations(f);
  const Eigen::Vector3d* translations = clip.frame_translations(f);
  for (std::size_t j = 0; j < layout_.size(); ++j) {
    const JointLayout& l = layout_[j];
    if (l.order.count > 0) {
      double angles[3], hint[3];
      if (previous) {
        for (int s = 0; s < l.order.count; ++s)
          hint[s] = previous[l.rotation_channel[s]] * kDegToRad;
      }
      quaternion_to_euler(l.order, rotations[j], angles, previous ? hint : nullptr);
      for (int s = 0; s < l.order.count; ++s) values[l.rotation_channel[s]] = angles[s] * kRadToDeg;
    }
    if (l.translated_slot >= 0) {
      const Eigen::Vector3d& t = translations[l.translated_slot];
      for (int a = 0; a < 3; ++a) {
        if (l.position_channel[a] >= 0) values[l.position_channel[a]] = t[a];
      }
    }
  }
}

std::vector<double> PoseChannels::all_rows(const Clip& clip) const {
  std::vector<double> rows(clip.frame_count * channel_count_);
  for (std::size_t f = 0; f < clip.frame_count; ++f) {
    double* row = rows.data() + f * channel_count_;
    from_clip(clip, f, row, f > 0 ? row - channel_count_ : nullptr);
  }
  return rows;
}

Clip clip_from_rows(const Skeleton& skeleton, double frame_time_s, const std::vector<double>& rows,
                    std::size_t frames) {
  Clip clip;
  clip.frame_time_s = frame_time_s;
  clip.joint_count = skeleton.joint_count();
  clip.translated_joints = skeleton.translated_joints();
  clip.resize(frames);
  const PoseChannels channels(skeleton);
  for (std::size_t f = 0; f < frames; ++f) {
    channels.to_clip(rows.data() + f * channels.channel_count(), clip, f);
  }
  return clip;
}

}  // namespace mocarc::motion
