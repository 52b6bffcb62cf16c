#include "motion/euler_anchor.h"

namespace mocarc::motion {

EulerReferences::EulerReferences(int joint_count, std::span<const EulerAnchor> anchors)
    : degrees_(static_cast<std::size_t>(joint_count)), anchors_(anchors) {}

void EulerReferences::advance_to(std::size_t frame) {
  while (next_ < anchors_.size() && anchors_[next_].frame <= frame) {
    const EulerAnchor& a = anchors_[next_++];
    if (a.joint < degrees_.size()) degrees_[a.joint] = a.degrees;
  }
}

std::vector<EulerAnchor> anchors_of_range(std::span<const EulerAnchor> anchors, int joint_count,
                                          std::size_t first, std::size_t count) {
  std::vector<EulerAnchor> out;
  if (count == 0) return out;
  EulerReferences at_first(joint_count, anchors);
  at_first.advance_to(first);
  for (int j = 0; j < joint_count; ++j) {
    const std::array<std::int32_t, 3>& d = at_first.degrees(j);
    if (d != std::array<std::int32_t, 3>{}) out.push_back({0, static_cast<std::uint32_t>(j), d});
  }
  for (const EulerAnchor& a : anchors) {
    if (a.frame <= first || a.frame >= first + count) continue;
    EulerAnchor shifted = a;
    shifted.frame = static_cast<std::uint32_t>(a.frame - first);
    out.push_back(shifted);
  }
  return out;
}

void append_anchors(std::vector<EulerAnchor>& anchors, std::size_t frames,
                    std::span<const EulerAnchor> more, int joint_count) {
  EulerReferences before(joint_count, anchors);
  before.advance_to(frames);
  EulerReferences after(joint_count, more);
  after.advance_to(0);
  for (int j = 0; j < joint_count; ++j) {
    if (before.degrees(j) != after.degrees(j)) {
      anchors.push_back(
          {static_cast<std::uint32_t>(frames), static_cast<std::uint32_t>(j), after.degrees(j)});
    }
  }
  for (const EulerAnchor& a : more) {
    if (a.frame == 0) continue;
    EulerAnchor shifted = a;
    shifted.frame = static_cast<std::uint32_t>(a.frame + frames);
    anchors.push_back(shifted);
  }
}

}  // namespace mocarc::motion
