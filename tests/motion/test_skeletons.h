// Small skeletons built in code for the motion tests.
#pragma once

#include "motion/skeleton.h"

namespace mocarc::motion::testing {

// Root (6 channels, ZXY) -> spine (3, ZYX) -> head with an End Site; root -> arm (2 channels)
// -> hand (position channels only, no End Site).
inline Skeleton small_skeleton() {
  using C = ChannelType;
  Skeleton s;
  s.joints.push_back(
      {"root",
       -1,
       {0, 0, 0},
       {C::kXposition, C::kYposition, C::kZposition, C::kZrotation, C::kXrotation, C::kYrotation},
       std::nullopt});
  s.joints.push_back(
      {"spine", 0, {0, 10, 0}, {C::kZrotation, C::kYrotation, C::kXrotation}, std::nullopt});
  s.joints.push_back({"head",
                      1,
                      {0, 5, 0},
                      {C::kXrotation, C::kYrotation, C::kZrotation},
                      Eigen::Vector3d(0, 2, 0)});
  s.joints.push_back({"arm", 0, {3, 8, 0}, {C::kYrotation, C::kZrotation}, std::nullopt});
  s.joints.push_back({"hand", 3, {4, 0, 0}, {C::kXposition, C::kZposition}, std::nullopt});
  return s;
}

}  // namespace mocarc::motion::testing
