// Body roles: which joint of a skeleton is its root, head, hands and feet, found from joint names
// so that clips of different skeletons compare (docs/search.md has the table). A small mapping
// file overrides the table where a skeleton names its joints otherwise.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/error.h"
#include "motion/skeleton.h"

namespace mocarc::search {

enum class Role { kRoot, kHead, kLeftHand, kRightHand, kLeftFoot, kRightFoot };
inline constexpr int kRoleCount = 6;

// "root", "head", "left_hand", "right_hand", "left_foot", "right_foot": the mapping file's names.
std::string_view role_name(Role role);

// Joint index per role, in Role order.
struct RoleMap {
  std::array<int, kRoleCount> joint{};
  int operator[](Role role) const { return joint[static_cast<int>(role)]; }
};

// Lines of a mapping file, `ROLE = JOINT` ('#' starts a comment). A role may be given several
// times: the first joint the skeleton has wins; a role none of whose joints the skeleton has
// falls back to the table, so one file may serve several skeletons.
struct RoleOverrides {
  std::vector<std::pair<Role, std::string>> joints;
  bool empty() const { return joints.empty(); }
};
// `where` names the file in messages (`roles.txt:3:1: unknown role 'hand'`).
Result<RoleOverrides> parse_role_overrides(std::string_view text, const std::string& where);

// The roles of `skeleton`; a role no joint fills is a kInvalidInput error naming it and what
// was looked for.
Result<RoleMap> find_roles(const motion::Skeleton& skeleton, const RoleOverrides& overrides = {});

}  // namespace mocarc::search
