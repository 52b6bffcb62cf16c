#include "io/asf_reader.h"

#include <algorithm>
#include <string>
#include <unordered_map>
#include <utility>

#include "io/text/diagnostics.h"
#include "io/text/line_parser.h"
#include "motion/skeleton.h"

namespace mocarc::io::acclaim {

bool AsfBone::has_translation() const {
  return std::any_of(dofs.begin(), dofs.end(), [](int d) { return !dof_is_rotation(d); });
}
bool AsfBone::has_rotation() const {
  return std::any_of(dofs.begin(), dofs.end(), dof_is_rotation);
}

namespace {

using text::lowercase;
using text::quoted;
using text::Token;

class AsfParser : public text::LineParser {
 public:
  AsfParser(std::string_view text, std::string_view file_name) : LineParser(text, file_name) {}

  Result<AsfSkeleton> parse() {
    MOCARC_RETURN_IF_ERROR(check_text("ASF"));
    MOCARC_RETURN_IF_ERROR(parse_sections());
    MOCARC_RETURN_IF_ERROR(resolve_hierarchy());
    return std::move(asf_);
  }

 private:
  Status parse_sections() {
    bool seen_root = false, seen_bonedata = false, seen_hierarchy = false, seen_units = false;
    bool seen_documentation = false;
    while (const std::vector<Token>* peeked = lines_.peek()) {
      const std::vector<Token> header = *peeked;
      lines_.consume();
      const std::string keyword = lowercase(header[0].text);
      if (keyword[0] != ':') {
        return fail(header[0], "expected a section keyword such as :bonedata, found " +
                                   quoted(header[0].text));
      }
      auto once = [&](bool& seen) -> Status {
        if (seen) return fail(header[0], "duplicate section " + quoted(header[0].text));
        seen = true;
        return Status::success();
      };
      auto no_values = [&]() -> Status {
        if (header.size() > 1) {
          return fail(header[1],
                      "unexpected " + quoted(header[1].text) + " after " + quoted(header[0].text));
        }
        return Status::success();
      };
      if (keyword == ":version" || keyword == ":name") {
        if (header.size() < 2) return fail(header[0], quoted(header[0].text) + " has no value");
      } else if (keyword == ":units") {
        MOCARC_RETURN_IF_ERROR(once(seen_units));
        MOCARC_RETURN_IF_ERROR(no_values());
        MOCARC_RETURN_IF_ERROR(parse_units());
      } else if (keyword == ":documentation") {
        MOCARC_RETURN_IF_ERROR(once(seen_documentation));
        // Free text up to the next section.
        while (!lines_.at_section_end()) lines_.consume();
      } else if (keyword == ":root") {
        MOCARC_RETURN_IF_ERROR(once(seen_root));
        MOCARC_RETURN_IF_ERROR(no_values());
        MOCARC_RETURN_IF_ERROR(parse_root(header[0]));
      } else if (keyword == ":bonedata") {
        MOCARC_RETURN_IF_ERROR(once(seen_bonedata));
        MOCARC_RETURN_IF_ERROR(no_values());
        MOCARC_RETURN_IF_ERROR(parse_bonedata());
      } else if (keyword == ":hierarchy") {
        MOCARC_RETURN_IF_ERROR(once(seen_hierarchy));
        MOCARC_RETURN_IF_ERROR(no_values());
        MOCARC_RETURN_IF_ERROR(parse_hierarchy());
      } else {
        return fail(header[0], "unknown ASF section " + quoted(header[0].text));
      }
    }
    const int end_line = lines_.line_number();
    if (!seen_root) return fail_at(end_line, 1, "ASF has no :root section");
    if (!seen_bonedata) return fail_at(end_line, 1, "ASF has no :bonedata section");
    if (!seen_hierarchy) return fail_at(end_line, 1, "ASF has no :hierarchy section");
    return Status::success();
  }

  Status parse_units() {
    while (!lines_.at_section_end()) {
      const std::vector<Token>& line = *lines_.peek();
      const std::string key = lowercase(line[0].text);
      if (key == "mass" || key == "length") {
        // Recorded by the file but not applied: lengths stay in the file's units (see the top).
        double value = 0.0;
        MOCARC_RETURN_IF_ERROR(numbers(line, 1, 1, &value));
        if (!(value > 0.0)) return fail(line[1], quoted(line[0].text) + " must be positive");
      } else if (key == "angle") {
        if (line.size() != 2) {
          return fail(line[0], "'angle' expects 'deg' or 'rad', found " +
                                   std::to_string(line.size() - 1) + " values");
        }
        const std::string unit = lowercase(line[1].text);
        if (unit == "deg" || unit == "degree" || unit == "degrees") {
          asf_.radians_per_unit = kRadiansPerDegree;
        } else if (unit == "rad" || unit == "radian" || unit == "radians") {
          asf_.radians_per_unit = 1.0;
        } else {
          return fail(line[1],
                      "unknown angle unit " + quoted(line[1].text) + " (expected deg or rad)");
        }
      } else {
        return fail(line[0], "unknown keyword " + quoted(line[0].text) + " in :units");
      }
      lines_.consume();
    }
    return Status::success();
  }

  // One token such as XYZ: a permutation of the three axis letters.
  Status axis_order(const Token& token, AxisOrder& out) const {
    const std::string s = lowercase(token.text);
    bool used[3] = {false, false, false};
    bool valid = s.size() == 3;
    for (std::size_t i = 0; valid && i < 3; ++i) {
      const int axis = s[i] - 'x';
      valid = axis >= 0 && axis < 3 && !used[axis];
      if (valid) {
        used[axis] = true;
        out.axes[i] = axis;
      }
    }
    if (!valid) {
      return fail(token,
                  "axis order " + quoted(token.text) + " is not a permutation of X, Y and Z");
    }
    return Status::success();
  }

  // Dof tokens after the keyword: rx ry rz tx ty tz (any order, each once).
  Status dof_list(const std::vector<Token>& line, bool is_root, std::vector<int>& out) const {
    if (line.size() < 2)
      return fail(line[0], quoted(line[0].text) + " lists no degrees of freedom");
    out.clear();
    for (std::size_t i = 1; i < line.size(); ++i) {
      const std::string t = lowercase(line[i].text);
      int dof = -1;
      if (t.size() == 2 && (t[0] == 'r' || t[0] == 't') && t[1] >= 'x' && t[1] <= 'z') {
        dof = (t[0] == 'r' ? kRx : kTx) + (t[1] - 'x');
      }
      if (dof < 0 && t == "l" && !is_root) {
        return fail(line[i], "dof 'l' (animated bone length) is not supported");
      }
      if (dof < 0) {
        return fail(line[i], "unknown degree of freedom " + quoted(line[i].text) +
                                 (is_root ? " (expected TX TY TZ RX RY RZ)"
                                          : " (expected rx ry rz tx ty tz)"));
      }
      if (std::find(out.begin(), out.end(), dof) != out.end()) {
        return fail(line[i], "degree of freedom " + quoted(line[i].text) + " is listed twice");
      }
      out.push_back(dof);
    }
    return Status::success();
  }

  Status parse_root(const Token& section) {
    const long long section_line = lines_.line_number();
    bool seen_order = false, seen_axis = false, seen_position = false, seen_orientation = false;
    while (!lines_.at_section_end()) {
      const std::vector<Token>& line = *lines_.peek();
      const std::string key = lowercase(line[0].text);
      auto once = [&](bool& seen) -> Status {
        if (seen) return fail(line[0], quoted(line[0].text) + " given twice in :root");
        seen = true;
        return Status::success();
      };
      if (key == "order") {
        MOCARC_RETURN_IF_ERROR(once(seen_order));
        MOCARC_RETURN_IF_ERROR(dof_list(line, /*is_root=*/true, asf_.root.order));
      } else if (key == "axis") {
        MOCARC_RETURN_IF_ERROR(once(seen_axis));
        if (line.size() != 2) {
          return fail(line[0], "'axis' in :root expects one axis order such as XYZ");
        }
        MOCARC_RETURN_IF_ERROR(axis_order(line[1], asf_.root.axis));
      } else if (key == "position") {
        MOCARC_RETURN_IF_ERROR(once(seen_position));
        MOCARC_RETURN_IF_ERROR(numbers(line, 1, 3, asf_.root.position.data()));
      } else if (key == "orientation") {
        MOCARC_RETURN_IF_ERROR(once(seen_orientation));
        MOCARC_RETURN_IF_ERROR(numbers(line, 1, 3, asf_.root.orientation));
      } else {
        return fail(line[0], "unknown keyword " + quoted(line[0].text) + " in :root");
      }
      lines_.consume();
    }
    if (!seen_order) {
      return fail_at(section_line, section.column,
                     ":root has no 'order' (the layout of the root's AMC values)");
    }
    return Status::success();
  }

  Status parse_bonedata() {
    while (!lines_.at_section_end()) {
      const std::vector<Token>& line = *lines_.peek();
      if (lowercase(line[0].text) != "begin" || line.size() != 1) {
        return fail(line[0],
                    "expected 'begin' of a bone in :bonedata, found " + quoted(line[0].text));
      }
      if (static_cast<int>(asf_.bones.size()) + 1 >= motion::SkeletonLimits::kMaxJoints) {
        return fail(line[0], "more bones than the cap of " +
                                 std::to_string(motion::SkeletonLimits::kMaxJoints - 1));
      }
      AsfBone bone;
      bone.line = lines_.line_number();
      bone.column = line[0].column;
      lines_.consume();
      MOCARC_RETURN_IF_ERROR(parse_bone(bone));
      asf_.bones.push_back(std::move(bone));
    }
    return Status::success();
  }

  Status parse_bone(AsfBone& bone) {
    bool seen_id = false, seen_name = false, seen_direction = false, seen_length = false,
         seen_axis = false, seen_dof = false, seen_limits = false, seen_bodymass = false,
         seen_cofmass = false;
    while (true) {
      if (lines_.at_section_end()) {
        return fail(1, "bone opened by 'begin' at line " + std::to_string(bone.line) +
                           " is not closed by 'end'");
      }
      const std::vector<Token>& line = *lines_.peek();
      const std::string key = lowercase(line[0].text);
      auto once = [&](bool& seen) -> Status {
        if (seen) return fail(line[0], quoted(line[0].text) + " given twice in one bone");
        seen = true;
        return Status::success();
      };
      double scratch[3];
      if (key == "end") {
        if (line.size() != 1)
          return fail(line[1], "unexpected " + quoted(line[1].text) + " after 'end'");
        lines_.consume();
        break;
      } else if (key == "id") {
        MOCARC_RETURN_IF_ERROR(once(seen_id));
        MOCARC_RETURN_IF_ERROR(numbers(line, 1, 1, scratch));
      } else if (key == "name") {
        MOCARC_RETURN_IF_ERROR(once(seen_name));
        if (line.size() != 2) return fail(line[0], "'name' expects one name without blanks");
        MOCARC_RETURN_IF_ERROR(add_name(line[1], bone));
      } else if (key == "direction") {
        MOCARC_RETURN_IF_ERROR(once(seen_direction));
        MOCARC_RETURN_IF_ERROR(numbers(line, 1, 3, bone.direction.data()));
      } else if (key == "length") {
        MOCARC_RETURN_IF_ERROR(once(seen_length));
        MOCARC_RETURN_IF_ERROR(numbers(line, 1, 1, &bone.length));
        if (bone.length < 0.0) return fail(line[1], "bone length is negative");
      } else if (key == "axis") {
        MOCARC_RETURN_IF_ERROR(once(seen_axis));
        if (line.size() != 5) {
          return fail(line[0], "'axis' expects three angles and an order such as XYZ, found " +
                                   std::to_string(line.size() - 1) + " values");
        }
        for (int a = 0; a < 3; ++a)
          MOCARC_RETURN_IF_ERROR(number(line[1 + a], bone.axis_angles[a]));
        MOCARC_RETURN_IF_ERROR(axis_order(line[4], bone.axis_order));
      } else if (key == "dof") {
        MOCARC_RETURN_IF_ERROR(once(seen_dof));
        MOCARC_RETURN_IF_ERROR(dof_list(line, /*is_root=*/false, bone.dofs));
      } else if (key == "limits") {
        MOCARC_RETURN_IF_ERROR(once(seen_limits));
        if (!seen_dof) return fail(line[0], "'limits' before 'dof'");
        MOCARC_RETURN_IF_ERROR(parse_limits(line[0], bone.dofs.size()));
        continue;  // parse_limits consumed its lines
      } else if (key == "bodymass") {
        MOCARC_RETURN_IF_ERROR(once(seen_bodymass));
        MOCARC_RETURN_IF_ERROR(numbers(line, 1, 1, scratch));
      } else if (key == "cofmass") {
        MOCARC_RETURN_IF_ERROR(once(seen_cofmass));
        MOCARC_RETURN_IF_ERROR(numbers(line, 1, 1, scratch));
      } else {
        return fail(line[0], "unknown keyword " + quoted(line[0].text) + " in :bonedata");
      }
      lines_.consume();
    }
    const char* missing = !seen_name        ? "name"
                          : !seen_direction ? "direction"
                          : !seen_length    ? "length"
                          : !seen_axis      ? "axis"
                                            : nullptr;
    if (missing) {
      return fail_at(bone.line, bone.column, std::string("bone has no '") + missing + "'");
    }
    return Status::success();
  }

  Status add_name(const Token& token, AsfBone& bone) {
    if (static_cast<int>(token.text.size()) > motion::SkeletonLimits::kMaxNameLength) {
      return fail(token, "bone name is longer than " +
                             std::to_string(motion::SkeletonLimits::kMaxNameLength) + " bytes");
    }
    if (lowercase(token.text) == "root") return fail(token, "a bone cannot be named 'root'");
    const auto [it, inserted] =
        bone_index_.emplace(token.text, static_cast<int>(asf_.bones.size()));
    if (!inserted) {
      return fail(token, "duplicate bone name " + quoted(token.text) + " (first at line " +
                             std::to_string(asf_.bones[it->second].line) + ")");
    }
    bone.name = token.text;
    return Status::success();
  }

  // `limits (lo hi)` once per dof, the pairs continuing on lines that start with '('. Values may
  // be inf or -inf. The limits are checked for form and otherwise not used.
  Status parse_limits(const Token& keyword, std::size_t expected_pairs) {
    const long long keyword_line = lines_.line_number();
    const long long keyword_column = keyword.column;
    std::size_t pairs = 0;
    int state = 0;  // 0: expect '(', 1: expect low, 2: expect high, 3: expect ')'
    bool first_line = true;
    while (true) {
      const std::vector<Token>* peeked = lines_.peek();
      if (!first_line && (peeked == nullptr || (*peeked)[0].text[0] != '(')) break;
      const std::vector<Token>& line = *peeked;
      for (std::size_t i = first_line ? 1 : 0; i < line.size(); ++i) {
        std::string_view rest = line[i].text;
        long long column = line[i].column;
        while (!rest.empty()) {
          if (state == 0 || state == 3) {
            const char want = state == 0 ? '(' : ')';
            if (rest[0] != want) {
              return fail(column,
                          std::string("expected '") + want + "' in limits, found " + quoted(rest));
            }
            if (state == 0 && pairs == expected_pairs) {
              return fail(column, "more limits than the " + std::to_string(expected_pairs) +
                                      " degrees of freedom");
            }
            if (state == 3) ++pairs;
            state = (state + 1) % 4;
            rest.remove_prefix(1);
            ++column;
            continue;
          }
          const std::size_t len = std::min(rest.find_first_of("()"), rest.size());
          const Token value{rest.substr(0, len), column};
          const std::string lower = lowercase(value.text);
          if (lower != "inf" && lower != "-inf" && lower != "+inf") {
            double ignored = 0.0;
            MOCARC_RETURN_IF_ERROR(number(value, ignored));
          }
          ++state;
          rest.remove_prefix(len);
          column += static_cast<long long>(len);
        }
      }
      lines_.consume();
      first_line = false;
      if (pairs == expected_pairs && state == 0) break;
    }
    if (pairs != expected_pairs || state != 0) {
      return fail_at(keyword_line, keyword_column,
                     "limits give " + std::to_string(pairs) + " complete pairs for " +
                         std::to_string(expected_pairs) + " degrees of freedom");
    }
    return Status::success();
  }

  struct HierarchyEntry {
    long long line = 0;
    std::vector<Token> tokens;
  };

  Status parse_hierarchy() {
    if (lines_.at_section_end() || lowercase((*lines_.peek())[0].text) != "begin") {
      return fail(1, ":hierarchy must open with 'begin'");
    }
    lines_.consume();
    while (true) {
      if (lines_.at_section_end()) return fail(1, ":hierarchy is not closed by 'end'");
      const std::vector<Token>& line = *lines_.peek();
      if (lowercase(line[0].text) == "end" && line.size() == 1) {
        lines_.consume();
        break;
      }
      if (line.size() < 2) {
        return fail(line[0], "hierarchy line names " + quoted(line[0].text) + " but no children");
      }
      hierarchy_.push_back({lines_.line_number(), line});
      lines_.consume();
    }
    return Status::success();
  }

  // Links parents and children, then checks that every bone hangs below the root, without
  // cycles, within the depth cap (iteratively: the depth is bounded by the cap, not the stack).
  Status resolve_hierarchy() {
    for (const HierarchyEntry& entry : hierarchy_) {
      const Token& parent_token = entry.tokens[0];
      int parent = kRootParent;
      if (parent_token.text != "root") {
        const auto it = bone_index_.find(parent_token.text);
        if (it == bone_index_.end()) {
          return fail_at(entry.line, parent_token.column,
                         "unknown bone " + quoted(parent_token.text) + " in :hierarchy");
        }
        parent = it->second;
      }
      for (std::size_t i = 1; i < entry.tokens.size(); ++i) {
        const Token& child_token = entry.tokens[i];
        const auto it = bone_index_.find(child_token.text);
        if (it == bone_index_.end()) {
          return fail_at(entry.line, child_token.column,
                         child_token.text == "root"
                             ? std::string("the root cannot be a child")
                             : "unknown bone " + quoted(child_token.text) + " in :hierarchy");
        }
        AsfBone& child = asf_.bones[it->second];
        if (child.parent != kNoParent) {
          return fail_at(entry.line, child_token.column,
                         "bone " + quoted(child_token.text) + " already has a parent (line " +
                             std::to_string(child.hierarchy_line) + ")");
        }
        if (it->second == parent) {
          return fail_at(entry.line, child_token.column,
                         "bone " + quoted(child_token.text) + " is its own parent");
        }
        child.parent = parent;
        child.hierarchy_line = entry.line;
        child.hierarchy_column = child_token.column;
        (parent == kRootParent ? asf_.root.children : asf_.bones[parent].children)
            .push_back(it->second);
      }
    }
    for (const AsfBone& bone : asf_.bones) {
      if (bone.parent == kNoParent) {
        return fail_at(bone.line, bone.column,
                       "bone " + quoted(bone.name) + " is not placed in :hierarchy");
      }
    }
    // Depth-first from the root; bones never reached sit on a parent cycle.
    std::vector<int> depth(asf_.bones.size(), -1);
    std::vector<int> stack(asf_.root.children.begin(), asf_.root.children.end());
    for (int b : stack) depth[b] = 1;
    while (!stack.empty()) {
      const int b = stack.back();
      stack.pop_back();
      const AsfBone& bone = asf_.bones[b];
      if (depth[b] > motion::SkeletonLimits::kMaxDepth) {
        return fail_at(bone.hierarchy_line, bone.hierarchy_column,
                       "hierarchy is deeper than the cap of " +
                           std::to_string(motion::SkeletonLimits::kMaxDepth));
      }
      for (int c : bone.children) {
        depth[c] = depth[b] + 1;
        stack.push_back(c);
      }
    }
    for (std::size_t b = 0; b < asf_.bones.size(); ++b) {
      if (depth[b] < 0) {
        const AsfBone& bone = asf_.bones[b];
        return fail_at(bone.hierarchy_line, bone.hierarchy_column,
                       "bone " + quoted(bone.name) +
                           " is not connected to the root: its parents form a cycle");
      }
    }
    return Status::success();
  }

  AsfSkeleton asf_;
  std::unordered_map<std::string_view, int> bone_index_;
  std::vector<HierarchyEntry> hierarchy_;
};

}  // namespace

Result<AsfSkeleton> read_asf(std::string_view text, std::string_view file_name) {
  return AsfParser(text, file_name).parse();
}

}  // namespace mocarc::io::acclaim
