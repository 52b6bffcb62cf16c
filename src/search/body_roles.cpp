#include "search/body_roles.h"

#include <algorithm>
#include <cctype>
#include <optional>

namespace mocarc::search {

namespace {

constexpr std::array<std::string_view, kRoleCount> kRoleNames = {
    "root", "head", "left_hand", "right_hand", "left_foot", "right_foot"};

enum class Side { kNone, kLeft, kRight };

// Words that say nothing about the body part: rig prefixes and "joint" (LHipJoint, joint_Root).
bool ignorable(std::string_view word) {
  return word == "joint" || word == "jnt" || word == "bip" || word == "bone" || word == "def" ||
         word == "mixamorig";
}

// Words a one-word lower-case name may carry behind its side ("lhand", "rightfoot").
bool role_word(std::string_view word) {
  return word == "hand" || word == "wrist" || word == "foot" || word == "ankle";
}

struct NameWords {
  Side side = Side::kNone;
  std::vector<std::string> words;  // lower case, side, digits and ignorable words removed
};

// Splits a joint name into lower-case words at separators, digits and case changes
// ("mixamorig:LeftHandIndex1" -> left hand index; "Hand_L" -> hand l; "lWrist" -> l wrist;
// "LHipJoint" -> l hip joint), then takes the side out.
NameWords name_words(std::string_view name) {
  if (auto colon = name.rfind(':'); colon != std::string_view::npos) name = name.substr(colon + 1);
  std::vector<std::string> raw;
  std::string word;
  auto flush = [&] {
    if (!word.empty()) raw.push_back(std::move(word));
    word.clear();
  };
  for (std::size_t i = 0; i < name.size(); ++i) {
    const unsigned char ch = static_cast<unsigned char>(name[i]);
    if (!std::isalpha(ch)) {
      flush();
      continue;
    }
    const bool upper = std::isupper(ch) != 0;
    if (upper && !word.empty()) {
      const bool prev_lower = std::islower(static_cast<unsigned char>(name[i - 1])) != 0;
      const bool next_lower =
          i + 1 < name.size() && std::islower(static_cast<unsigned char>(name[i + 1])) != 0;
      // "LeftHand": a capital after a lower-case letter; "LHip": the last capital of a run
      // that a lower-case letter follows.
      if (prev_lower || next_lower) flush();
    }
    word.push_back(static_cast<char>(std::tolower(ch)));
  }
  flush();

  NameWords out;
  for (std::string& w : raw) {
    if (ignorable(w)) continue;
    Side side = Side::kNone;
    if (w == "left" || w == "l") side = Side::kLeft;
    if (w == "right" || w == "r") side = Side::kRight;
    if (side == Side::kNone) {
      // One lower-case word holding its side: "lhand", "rfoot", "lefthand", "rightankle".
      for (auto [prefix, s] : {std::pair<std::string_view, Side>{"left", Side::kLeft},
                               {"right", Side::kRight},
                               {"l", Side::kLeft},
                               {"r", Side::kRight}}) {
        if (w.size() > prefix.size() && w.compare(0, prefix.size(), prefix) == 0 &&
            role_word(std::string_view(w).substr(prefix.size()))) {
          side = s;
          w = w.substr(prefix.size());
          break;
        }
      }
      if (side != Side::kNone) {
        if (out.side == Side::kNone) out.side = side;
        out.words.push_back(std::move(w));
        continue;
      }
      out.words.push_back(std::move(w));
      continue;
    }
    if (out.side == Side::kNone) out.side = side;
  }
  return out;
}

// How well a joint's words fit a role: 0 best, larger worse, nullopt not at all.
std::optional<int> fit(Role role, const NameWords& n) {
  const auto is = [&](std::initializer_list<std::string_view> words) {
    return n.words.size() == words.size() &&
           std::equal(words.begin(), words.end(), n.words.begin());
  };
  const auto sided = [&](Side want) { return n.side == want; };
  switch (role) {
    case Role::kRoot:
      if (n.side != Side::kNone) return std::nullopt;
      if (is({"hips"})) return 0;
      if (is({"hip"})) return 1;
      if (is({"pelvis"})) return 2;
      if (is({"root"})) return 3;
      return std::nullopt;
    case Role::kHead:
      if (n.side != Side::kNone || n.words.empty()) return std::nullopt;
      if (is({"head"})) return 0;
      if (n.words.back() == "head") return 1;  // games105's torso_head
      return std::nullopt;
    case Role::kLeftHand:
    case Role::kRightHand:
      if (!sided(role == Role::kLeftHand ? Side::kLeft : Side::kRight)) return std::nullopt;
      if (is({"hand"})) return 0;
      if (is({"wrist"})) return 1;
      return std::nullopt;
    case Role::kLeftFoot:
    case Role::kRightFoot:
      if (!sided(role == Role::kLeftFoot ? Side::kLeft : Side::kRight)) return std::nullopt;
      if (is({"foot"})) return 0;
      if (is({"ankle"})) return 1;
      return std::nullopt;
  }
  return std::nullopt;
}

constexpr std::string_view kLookedFor[kRoleCount] = {
    "Hips, Hip, Pelvis or Root",
    "Head",
    "a left Hand or Wrist (LeftHand, Hand_L, lhand, lWrist ...)",
    "a right Hand or Wrist (RightHand, Hand_R, rhand, rWrist ...)",
    "a left Foot or Ankle (LeftFoot, Foot_L, lfoot, lAnkle ...)",
    "a right Foot or Ankle (RightFoot, Foot_R, rfoot, rAnkle ...)"};

std::string trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r");
  return std::string(s.substr(first, last - first + 1));
}

}  // namespace

std::string_view role_name(Role role) { return kRoleNames[static_cast<int>(role)]; }

Result<RoleOverrides> parse_role_overrides(std::string_view text, const std::string& where) {
  RoleOverrides out;
  std::size_t line_start = 0;
  for (int line = 1; line_start <= text.size(); ++line) {
    auto end = text.find('\n', line_start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view row = text.substr(line_start, end - line_start);
    line_start = end + 1;
    if (auto hash = row.find('#'); hash != std::string_view::npos) row = row.substr(0, hash);
    const std::string content = trim(row);
    if (content.empty()) continue;
    const std::string at = where + ":" + std::to_string(line) + ":1: ";
    const auto equals = content.find('=');
    if (equals == std::string::npos) {
      return make_error(ErrorCode::kInvalidInput, at + "expected ROLE = JOINT");
    }
    const std::string role = trim(std::string_view(content).substr(0, equals));
    const std::string joint = trim(std::string_view(content).substr(equals + 1));
    const auto known = std::find(kRoleNames.begin(), kRoleNames.end(), role);
    if (known == kRoleNames.end()) {
      return make_error(ErrorCode::kInvalidInput,
                        at + "unknown role '" + role +
                            "' (use root, head, left_hand, right_hand, left_foot, right_foot)");
    }
    if (joint.empty()) return make_error(ErrorCode::kInvalidInput, at + "no joint for " + role);
    out.joints.emplace_back(static_cast<Role>(known - kRoleNames.begin()), joint);
  }
  return out;
}

Result<RoleMap> find_roles(const motion::Skeleton& skeleton, const RoleOverrides& overrides) {
  RoleMap map;
  map.joint.fill(-1);
  for (const auto& [role, joint] : overrides.joints) {
    int& slot = map.joint[static_cast<int>(role)];
    if (slot < 0) slot = skeleton.find(joint);
  }
  std::vector<NameWords> names;
  names.reserve(skeleton.joints.size());
  for (const motion::Joint& j : skeleton.joints) names.push_back(name_words(j.name));
  std::string missing;
  for (int r = 0; r < kRoleCount; ++r) {
    if (map.joint[r] >= 0) continue;
    int best_fit = 1 << 30;
    for (int j = 0; j < skeleton.joint_count(); ++j) {
      const auto f = fit(static_cast<Role>(r), names[j]);
      if (f && *f < best_fit) {  // the first joint of the best fit, in depth-first order
        best_fit = *f;
        map.joint[r] = j;
      }
    }
    // Without a named pelvis, the skeleton's root joint is the body's root.
    if (map.joint[r] < 0 && static_cast<Role>(r) == Role::kRoot && skeleton.joint_count() > 0)
      map.joint[r] = 0;
    if (map.joint[r] < 0) {
      missing += (missing.empty() ? "" : "; ") + std::string(kRoleNames[r]) + ": no joint named " +
                 std::string(kLookedFor[r]);
    }
  }
  if (!missing.empty()) {
    return make_error(ErrorCode::kInvalidInput,
                      "no body roles (" + missing + "); give a role mapping file (docs/search.md)");
  }
  return map;
}

}  // namespace mocarc::search
