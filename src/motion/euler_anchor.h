// Which of the many Euler angle sets of a rotation a clip's channels are written with. A joint's
// rotation channels are written as the angle set nearest its reference angles; an anchor sets new
// reference angles from a frame on. The reader follows the source's angles (across its wraps at
// 180 degrees) and notes an anchor wherever they move too far from the reference, so every
// frame's angles depend on that frame's rotation and the anchors alone: any range converts to the
// same numbers as the whole clip, and the channels never jump where the source's do not
// (docs/codec.md, "Euler anchors").
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace mocarc::motion {

// Reference angles are multiples of kAnchorStepDegrees (a byte each when stored). An anchor is
// set where the source's angle set is no longer the nearest one to the reference with room to
// spare: each angle more than kAnchorTurnMarginDegrees inside half a turn, the other branch of a
// three-axis set at least kAnchorBranchMarginDegrees further (in summed angles). The room is for
// a decoded rotation's error, which moves its angles by far less.
inline constexpr std::int32_t kAnchorStepDegrees = 15;
inline constexpr double kAnchorTurnMarginDegrees = 30.0;
inline constexpr double kAnchorBranchMarginDegrees = 90.0;
// Source angles beyond this many degrees are not followed (no anchor): a double there cannot
// place a rotation to a degree anyway.
inline constexpr double kMaxAnchorDegrees = 1e6;

struct EulerAnchor {
  std::uint32_t frame = 0;  // the first frame it applies to
  std::uint32_t joint = 0;
  // The reference angles of the joint's rotation channels, in the order of its channels, each a
  // multiple of kAnchorStepDegrees; those past its channel count are 0.
  std::array<std::int32_t, 3> degrees{};

  bool operator==(const EulerAnchor&) const = default;
};

// The reference angles of every joint while frames are visited in ascending order. Joints start
// at 0 degrees.
class EulerReferences {
 public:
  EulerReferences(int joint_count, std::span<const EulerAnchor> anchors);
  // Applies the anchors of every frame up to and including `frame`, which must not decrease.
  void advance_to(std::size_t frame);
  const std::array<std::int32_t, 3>& degrees(int joint) const { return degrees_[joint]; }

 private:
  std::vector<std::array<std::int32_t, 3>> degrees_;
  std::span<const EulerAnchor> anchors_;
  std::size_t next_ = 0;
};

// The anchors that frames [first, first + count) of a clip with `anchors` need on their own,
// frames counted from `first`: those in the range, and at its first frame, the references in
// force there where they are not 0.
std::vector<EulerAnchor> anchors_of_range(std::span<const EulerAnchor> anchors, int joint_count,
                                          std::size_t first, std::size_t count);

// Appends to `anchors` (those of a clip of `frames` frames) what `more` (frames counted from
// their own start) needs to hold after it: the joints whose references differ at the seam, then
// the rest shifted by `frames`.
void append_anchors(std::vector<EulerAnchor>& anchors, std::size_t frames,
                    std::span<const EulerAnchor> more, int joint_count);

}  // namespace mocarc::motion
