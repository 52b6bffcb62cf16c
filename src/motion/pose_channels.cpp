#include "motion/pose_channels.h"

#include <cmath>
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
                             const EulerReferences& references) const {
  const Eigen::Quaterniond* rotations = clip.frame_rotations(f);
  const Eigen::Vector3d* translations = clip.frame_translations(f);
  for (std::size_t j = 0; j < layout_.size(); ++j) {
    const JointLayout& l = layout_[j];
    if (l.order.count > 0) {
      const std::array<std::int32_t, 3>& reference = references.degrees(static_cast<int>(j));
      double angles[3], hint[3];
      for (int s = 0; s < l.order.count; ++s) hint[s] = reference[s] * kDegToRad;
      quaternion_to_euler(l.order, rotations[j], angles, hint);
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
  EulerReferences references(clip.joint_count, clip.euler_anchors);
  for (std::size_t f = 0; f < clip.frame_count; ++f) {
    references.advance_to(f);
    from_clip(clip, f, rows.data() + f * channel_count_, references);
  }
  return rows;
}

std::vector<EulerAnchor> PoseChannels::continuous_anchors(const Clip& clip) const {
  AnchorFinder finder(*this);
  std::vector<double> row(channel_count_);
  for (std::size_t f = 0; f < clip.frame_count; ++f) {
    const Eigen::Quaterniond* rotations = clip.frame_rotations(f);
    for (std::size_t j = 0; j < layout_.size(); ++j) {
      const JointLayout& l = layout_[j];
      if (l.order.count == 0) continue;
      double angles[3], hint[3];
      for (int s = 0; s < l.order.count; ++s) hint[s] = row[l.rotation_channel[s]] * kDegToRad;
      quaternion_to_euler(l.order, rotations[j], angles, hint);
      for (int s = 0; s < l.order.count; ++s) row[l.rotation_channel[s]] = angles[s] * kRadToDeg;
    }
    finder.add_row(row.data());
  }
  return finder.take();
}

PoseChannels::AnchorFinder::AnchorFinder(const PoseChannels& channels)
    : channels_(channels),
      followed_(static_cast<std::size_t>(channels.channel_count_)),
      degrees_(channels.layout_.size()) {}

namespace {

// Whether the angle set `angles` (degrees) is, with room to spare, the one nearest `reference`
// among the sets of its rotation: each angle well inside half a turn of its reference, and for
// three axes the other branch (a + 180, 180 - b, c + 180) well behind (docs/codec.md,
// "Euler anchors").
bool nearest_with_margin(const double* angles, const std::array<std::int32_t, 3>& reference,
                         int count) {
  double cost = 0.0;
  for (int s = 0; s < count; ++s) {
    const double distance = std::abs(angles[s] - reference[s]);
    if (distance > 180.0 - kAnchorTurnMarginDegrees) return false;
    cost += distance;
  }
  if (count < 3) return true;
  const double other[3] = {angles[0] + 180.0, 180.0 - angles[1], angles[2] + 180.0};
  double other_cost = 0.0;
  for (int s = 0; s < 3; ++s) {
    const double wrapped = other[s] + 360.0 * std::round((reference[s] - other[s]) / 360.0);
    other_cost += std::abs(wrapped - reference[s]);
  }
  return other_cost - cost >= kAnchorBranchMarginDegrees;
}

}  // namespace

void PoseChannels::AnchorFinder::add_row(const double* values) {
  for (std::size_t j = 0; j < channels_.layout_.size(); ++j) {
    const JointLayout& l = channels_.layout_[j];
    if (l.order.count == 0) continue;
    double angles[3];
    bool followable = true;
    for (int s = 0; s < l.order.count; ++s) {
      const int c = l.rotation_channel[s];
      double v = values[c];
      // A source that wraps its angles (179 to -179) is followed across the wrap: the rows stay
      // continuous, and the wrap costs no anchor.
      if (frame_ > 0) v += 360.0 * std::round((followed_[c] - v) / 360.0);
      if (!(std::abs(v) <= kMaxAnchorDegrees)) {  // NaN too
        followable = false;
        break;
      }
      followed_[c] = angles[s] = v;
    }
    std::array<std::int32_t, 3>& reference = degrees_[j];
    if (!followable || nearest_with_margin(angles, reference, l.order.count)) continue;
    for (int s = 0; s < l.order.count; ++s) {
      reference[s] = kAnchorStepDegrees *
                     static_cast<std::int32_t>(std::lround(angles[s] / kAnchorStepDegrees));
    }
    anchors_.push_back({frame_, static_cast<std::uint32_t>(j), reference});
  }
  ++frame_;
}

Clip frames_from_rows(const Skeleton& skeleton, double frame_time_s,
                      const std::vector<double>& rows, std::size_t frames) {
  Clip clip;
  clip.frame_time_s = frame_time_s;
  clip.joint_count = skeleton.joint_count();
  clip.translated_joints = skeleton.translated_joints();
  clip.resize(frames);
  const PoseChannels channels(skeleton);
  for (std::size_t f = 0; f < frames; ++f)
    channels.to_clip(rows.data() + f * channels.channel_count(), clip, f);
  return clip;
}

Clip clip_from_rows(const Skeleton& skeleton, double frame_time_s, const std::vector<double>& rows,
                    std::size_t frames) {
  Clip clip = frames_from_rows(skeleton, frame_time_s, rows, frames);
  const PoseChannels channels(skeleton);
  PoseChannels::AnchorFinder anchors(channels);
  for (std::size_t f = 0; f < frames; ++f)
    anchors.add_row(rows.data() + f * channels.channel_count());
  clip.euler_anchors = anchors.take();
  return clip;
}

ChannelRows::ChannelRows(const PoseChannels& channels, const Clip& clip,
                         std::span<const double> given)
    : channels_(channels),
      clip_(clip),
      given_(given),
      references_(clip.joint_count, clip.euler_anchors),
      own_(given.empty() ? static_cast<std::size_t>(channels.channel_count()) : 0) {}

const double* ChannelRows::row(std::size_t f) {
  // given_.data() is null when no rows are given: no offset from it (undefined behaviour).
  if (!given_.empty())
    return given_.data() + f * static_cast<std::size_t>(channels_.channel_count());
  references_.advance_to(f);
  channels_.from_clip(clip_, f, own_.data(), references_);
  return own_.data();
}

}  // namespace mocarc::motion
