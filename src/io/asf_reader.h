// ASF reader: the Acclaim skeleton file as CMU (VICON BodyLanguage export) and HDM05 write it,
// parsed into what the file says (the skeleton the archive stores is built from it by
// io/acclaim_layout.h). Private to io/: read_asf_amc (io/asf_amc_reader.h) is the public entry.
//
// Conventions, and why:
// - Lengths are kept as written: `:units length` (CMU writes 0.45) and `mass` are checked and
//   not applied; the archive's `cmu` unit declares what one such unit is.
// - Angles: `:units angle deg|rad` governs the ASF's axis and orientation values.
// - An axis or dof order lists rotations in the order they apply to a vector, so `dof rx ry rz`
//   means M = Rz * Ry * Rx (as in the CMU viewer). `axis a b c XYZ` holds the angles about
//   X, Y and Z in that fixed slot order; the letters give only the application order.
// - `limits` are checked for form and not used. Dof `l` (animated bone length) is rejected.
#pragma once

#include <Eigen/Core>
#include <numbers>
#include <string_view>
#include <vector>

#include "core/error.h"

namespace mocarc::io::acclaim {

inline constexpr double kRadiansPerDegree = std::numbers::pi / 180.0;
inline constexpr int kNoParent = -2;  // a bone the hierarchy has not placed yet
inline constexpr int kRootParent = -1;

// Degrees of freedom, numbered as motion::ChannelType numbers channels.
enum Dof : int { kTx = 0, kTy = 1, kTz = 2, kRx = 3, kRy = 4, kRz = 5 };
inline bool dof_is_rotation(int dof) { return dof >= kRx; }
inline int dof_axis(int dof) { return dof % 3; }

// Application order of three axis rotations: axes[0] applies first.
struct AxisOrder {
  int axes[3] = {0, 1, 2};
};

struct AsfBone {
  std::string_view name;  // into the ASF text
  long long line = 0;     // of `begin`
  long long column = 0;
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();
  double length = 0.0;
  double axis_angles[3] = {0.0, 0.0, 0.0};  // about X, Y, Z, in the ASF angle unit
  AxisOrder axis_order;
  std::vector<int> dofs;  // in file (and AMC value) order
  int parent = kNoParent;
  long long hierarchy_line = 0;  // where the hierarchy names it as a child
  long long hierarchy_column = 0;
  std::vector<int> children;

  bool has_translation() const;
  bool has_rotation() const;
};

struct AsfRoot {
  std::vector<int> order;  // dofs in AMC value order
  AxisOrder axis;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double orientation[3] = {0.0, 0.0, 0.0};  // ASF angle unit
  std::vector<int> children;
};

// A parsed ASF whose hierarchy is resolved: every bone below the root, no cycles, within
// motion::SkeletonLimits. Names point into the text, which must outlive it.
struct AsfSkeleton {
  AsfRoot root;
  std::vector<AsfBone> bones;
  double radians_per_unit = kRadiansPerDegree;  // ASF `:units angle`
};

// `file_name` is used only in messages ("FILE:LINE:COL: what is wrong").
Result<AsfSkeleton> read_asf(std::string_view text, std::string_view file_name);

}  // namespace mocarc::io::acclaim
