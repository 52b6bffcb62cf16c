// ASF/AMC reader. The Acclaim formats as CMU (VICON BodyLanguage export) and HDM05 write them.
//
// Conventions, and why:
// - Lengths are kept as written: joint offsets are direction * length and the root position is
//   the AMC value, WITHOUT the `:units length` multiplier (CMU writes 0.45). The archive's `cmu`
//   unit declares what one such unit is, so no scaling happens here.
// - Angles: the ASF `:units angle deg|rad` governs the ASF's axis and orientation values; the
//   AMC's `:DEGREES` / `:RADIANS` marker governs the AMC's values (the ASF unit when it has none).
// - The AMC has no frame time: 1/120 s, the rate of both CMU and HDM05 captures.
// - An axis or dof order lists rotations in the order they apply to a vector, so `dof rx ry rz`
//   means M = Rz * Ry * Rx (as in the CMU viewer). `axis a b c XYZ` holds the angles about
//   X, Y and Z in that fixed slot order; the letters give only the application order.
// - AMC root translations are absolute positions (the ASF `position` is the rest value, kept for
//   axes the root `order` does not animate).
// - Layout: joint 0 is "root" (Xposition Yposition Zposition and three rotation channels), then
//   one joint per bone, depth-first in :hierarchy order. A bone with rotation dofs gets three
//   rotation channels (L = C M C^-1 needs all three axes unless C = I): its dof order reversed
//   when it has all three, so that BVH angles equal AMC angles where C = I, else Z Y X. A bone
//   with translation dofs gets three position channels; a bone without dofs gets none.
// - Every bone with dofs must have one line in every frame; frame numbers rise by one from
//   whatever the first is. `limits` are checked for form and not used. Dof `l` is rejected.
//
// Kinematics. Bone b has the axis rotation C_b (its local frame, in global coordinates) and the
// dof rotation M_b. Acclaim composes, for the bone's world frame W_b,
//   W_b = W_parent * C_parent^-1 * C_b * M_b,      W_root = C_root * M_root,
// and draws the bone from its start (the parent's end) to start + W_b * C_b^-1 * (dir_b * len_b),
// dir_b being given in the global rest frame. With G_b = W_b * C_b^-1 (the rotation relative to
// the global rest pose) this is
//   G_b = G_parent * (C_b * M_b * C_b^-1),   end_b = start_b + G_b * (dir_b * len_b),
// which is exactly the BVH form G_j = G_parent * R_j with rest offsets in the global rest frame:
// joint b sits at the bone's start, its local rotation is L_b = C_b * M_b * C_b^-1, and the
// offset of each child of b is dir_b * len_b (zero for the root's children: they start at the
// root). Translation dofs (tx ty tz) move a bone along its own axes C_b before its rotation,
// so the local translation is dir_parent * len_parent + C_b * t.
#include "io/asf_amc_reader.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "io/file_text.h"
#include "motion/clip.h"
#include "motion/skeleton.h"

namespace mocarc::io {

namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;
using motion::ChannelType;

constexpr double kAmcFrameTimeS = 1.0 / 120.0;
constexpr double kRadiansPerDegree = std::numbers::pi / 180.0;
constexpr int kNoParent = -2;  // a bone the hierarchy has not placed yet
constexpr int kRootParent = -1;

// Degrees of freedom, numbered as motion::ChannelType numbers channels.
enum Dof : int { kTx = 0, kTy = 1, kTz = 2, kRx = 3, kRy = 4, kRz = 5 };
bool dof_is_rotation(int dof) { return dof >= kRx; }
int dof_axis(int dof) { return dof % 3; }

std::string lowercase(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return out;
}

std::string quoted(std::string_view s) {
  // Long or binary tokens are cut so that a message stays one readable line.
  constexpr std::size_t kMaxShown = 40;
  std::string out = "'";
  for (std::size_t i = 0; i < s.size() && i < kMaxShown; ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    out += (c < 0x20 || c == 0x7f) ? '?' : static_cast<char>(c);
  }
  if (s.size() > kMaxShown) out += "...";
  return out + "'";
}

Quaterniond axis_angle(int axis, double angle_rad) {
  return Quaterniond(Eigen::AngleAxisd(angle_rad, Vector3d::Unit(axis)));
}

// --- Lines and tokens ------------------------------------------------------------------------

struct Token {
  std::string_view text;
  long long column = 0;  // 1-based byte column
};

// Walks the text one line at a time (LF or CRLF), yielding the lines that hold something other
// than blanks and `#` comments, split at blanks.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text) : text_(text) {}

  // The next significant line, or nullptr at the end of the text. Stays valid until consume().
  const std::vector<Token>* peek() {
    while (!has_line_) {
      if (position_ >= text_.size()) return nullptr;
      std::size_t end = text_.find('\n', position_);
      if (end == std::string_view::npos) end = text_.size();
      const std::string_view line = text_.substr(position_, end - position_);
      line_offset_ = position_;
      position_ = end + 1;
      ++line_number_;
      tokenize(line);
      has_line_ = !tokens_.empty() && tokens_[0].text[0] != '#';
    }
    return &tokens_;
  }
  void consume() { has_line_ = false; }
  // Byte offset in the text of the line of the last peek().
  std::size_t line_offset() const { return line_offset_; }
  // The line of the last peek(); after the end, the last line of the text.
  long long line_number() const { return line_number_ == 0 ? 1 : line_number_; }
  // True at the end of the text or when the next significant line opens a section (":name").
  bool at_section_end() {
    const std::vector<Token>* line = peek();
    return line == nullptr || (*line)[0].text[0] == ':';
  }

 private:
  void tokenize(std::string_view line) {
    tokens_.clear();
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && is_blank(line[i])) ++i;
      const std::size_t start = i;
      while (i < line.size() && !is_blank(line[i])) ++i;
      if (i > start) {
        tokens_.push_back({line.substr(start, i - start), static_cast<long long>(start) + 1});
      }
    }
  }
  static bool is_blank(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
  }

  std::string_view text_;
  std::size_t position_ = 0;
  std::size_t line_offset_ = 0;
  long long line_number_ = 0;
  bool has_line_ = false;
  std::vector<Token> tokens_;
};

// Shared by the ASF and AMC parsers: the file name for messages, number parsing, the checks that
// every reader applies to a whole text.
class TextParser {
 protected:
  TextParser(std::string_view text, std::string_view file_name)
      : text_(text), file_(file_name), lines_(text) {}

  Error fail_at(long long line, long long column, const std::string& what) const {
    return make_error(ErrorCode::kInvalidInput, std::string(file_) + ":" + std::to_string(line) +
                                                    ":" + std::to_string(column) + ": " + what);
  }
  Error fail(long long column, const std::string& what) const {
    return fail_at(lines_.line_number(), column, what);
  }
  Error fail(const Token& token, const std::string& what) const { return fail(token.column, what); }

  // Empty text, binary bytes, oversize: rejected before any parsing.
  Status check_text(std::string_view what) const {
    if (text_.size() > ReadLimits::kMaxFileBytes) {
      return fail_at(1, 1,
                     std::string(what) + " file is larger than the cap of " +
                         std::to_string(ReadLimits::kMaxFileBytes) + " bytes");
    }
    if (text_.find_first_not_of(" \t\r\n\v\f") == std::string_view::npos) {
      return fail_at(1, 1, "empty " + std::string(what) + " file");
    }
    const std::size_t nul = text_.find('\0');
    if (nul != std::string_view::npos) {
      const std::string_view before = text_.substr(0, nul);
      const long long line = 1 + std::count(before.begin(), before.end(), '\n');
      const std::size_t line_start = before.rfind('\n');
      const long long column =
          static_cast<long long>(line_start == std::string_view::npos ? nul
                                                                      : nul - line_start - 1) +
          1;
      return fail_at(line, column, "binary data (a NUL byte) in an " + std::string(what) + " file");
    }
    return Status::success();
  }

  // A whole token as a finite number no larger in magnitude than ReadLimits::kMaxAbsValue.
  // Accepts what C's strtod does in files (a leading '+', exponents of any width: 1.2e-005).
  Status number(const Token& token, double& out) const {
    std::string_view s = token.text;
    if (s.size() > 1 && s[0] == '+' && s[1] != '-' && s[1] != '+') s.remove_prefix(1);
    const char* end = s.data() + s.size();
    const auto [ptr, ec] = std::from_chars(s.data(), end, out, std::chars_format::general);
    if (ec == std::errc::result_out_of_range) {
      return fail(token, "number " + quoted(token.text) + " is out of range");
    }
    if (ec != std::errc() || ptr != end) {
      return fail(token, "malformed number " + quoted(token.text));
    }
    if (!std::isfinite(out)) return fail(token, quoted(token.text) + " is not a finite number");
    if (std::abs(out) > ReadLimits::kMaxAbsValue) {
      return fail(token, "value " + quoted(token.text) + " is out of range (magnitude over " +
                             std::to_string(static_cast<long long>(ReadLimits::kMaxAbsValue)) +
                             ")");
    }
    return Status::success();
  }

  // `count` numbers from tokens [first, first + count) of `line`, which must hold exactly that.
  Status numbers(const std::vector<Token>& line, std::size_t first, std::size_t count,
                 double* out) const {
    const std::size_t found = line.size() - first;
    if (found != count) {
      const Token& where = found > count ? line[first + count] : line[0];
      return fail(where, quoted(line[0].text) + " expects " + std::to_string(count) +
                             (count == 1 ? " value" : " values") + ", found " +
                             std::to_string(found));
    }
    for (std::size_t i = 0; i < count; ++i) MOCARC_RETURN_IF_ERROR(number(line[first + i], out[i]));
    return Status::success();
  }

  std::string_view text_;
  std::string_view file_;
  LineCursor lines_;
};

// --- ASF -------------------------------------------------------------------------------------

// Application order of three axis rotations: axes[0] applies first.
struct AxisOrder {
  int axes[3] = {0, 1, 2};
};

// R = R_axes[2] * R_axes[1] * R_axes[0], each R_a the rotation by angles_rad[a] (slot per axis).
Quaterniond compose_axis_rotation(const AxisOrder& order, const double angles_rad[3]) {
  Quaterniond r = Quaterniond::Identity();
  for (int a : order.axes) r = axis_angle(a, angles_rad[a]) * r;
  return r;
}

struct AsfBone {
  std::string_view name;
  long long line = 0;  // of `begin`
  long long column = 0;
  Vector3d direction = Vector3d::Zero();
  double length = 0.0;
  double axis_angles[3] = {0.0, 0.0, 0.0};  // about X, Y, Z, in the ASF angle unit
  AxisOrder axis_order;
  std::vector<int> dofs;  // in file (and AMC value) order
  int parent = kNoParent;
  long long hierarchy_line = 0;  // where the hierarchy names it as a child
  long long hierarchy_column = 0;
  std::vector<int> children;

  bool has_translation() const {
    return std::any_of(dofs.begin(), dofs.end(), [](int d) { return !dof_is_rotation(d); });
  }
  bool has_rotation() const { return std::any_of(dofs.begin(), dofs.end(), dof_is_rotation); }
};

struct AsfRoot {
  std::vector<int> order;  // dofs in AMC value order
  AxisOrder axis;
  Vector3d position = Vector3d::Zero();
  double orientation[3] = {0.0, 0.0, 0.0};  // ASF angle unit
  std::vector<int> children;
};

struct AsfSkeleton {
  AsfRoot root;
  std::vector<AsfBone> bones;
  double radians_per_unit = kRadiansPerDegree;  // ASF `:units angle`
};

class AsfParser : public TextParser {
 public:
  AsfParser(std::string_view text, std::string_view file_name) : TextParser(text, file_name) {}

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

// --- Skeleton --------------------------------------------------------------------------------

// How one joint turns AMC values into its local rotation and translation.
struct JointPlan {
  int joint = 0;
  std::vector<int> dofs;     // AMC value order
  int first_value = 0;       // index of its first value in one AMC frame
  Quaterniond axis;          // C
  Quaterniond axis_inverse;  // C^-1
  Vector3d rest_offset = Vector3d::Zero();
  int translated_slot = -1;  // index in Clip::translated_joints, or -1
  bool is_root = false;
};

struct Layout {
  motion::Skeleton skeleton;
  std::vector<JointPlan> plans;  // joint order; plans[0] is the root
  // AMC name -> index into plans, for the root and every bone with dofs.
  std::unordered_map<std::string_view, int> amc_slot;
  int values_per_frame = 0;
};

// BVH rotation channels whose product R = R_c0 * R_c1 * R_c2 is the dof rotation when the bone
// has all three rotation dofs (the dof order reversed, since the first dof applies first), and
// Z Y X otherwise: L = C * M * C^-1 needs all three axes whenever C is not the identity.
void add_rotation_channels(const std::vector<int>& dofs, std::vector<ChannelType>& channels) {
  std::vector<int> rotations;
  for (int d : dofs) {
    if (dof_is_rotation(d)) rotations.push_back(d);
  }
  if (rotations.size() != 3) rotations = {kRx, kRy, kRz};
  for (auto it = rotations.rbegin(); it != rotations.rend(); ++it) {
    channels.push_back(static_cast<ChannelType>(*it));
  }
}

Layout build_layout(const AsfSkeleton& asf) {
  Layout layout;
  std::vector<motion::Joint>& joints = layout.skeleton.joints;
  const double unit = asf.radians_per_unit;

  motion::Joint root;
  root.name = "root";
  root.offset = asf.root.position;
  root.channels = {ChannelType::kXposition, ChannelType::kYposition, ChannelType::kZposition};
  add_rotation_channels(asf.root.order, root.channels);
  joints.push_back(root);
  JointPlan root_plan;
  root_plan.is_root = true;
  root_plan.dofs = asf.root.order;
  const double orientation_rad[3] = {asf.root.orientation[0] * unit, asf.root.orientation[1] * unit,
                                     asf.root.orientation[2] * unit};
  root_plan.axis = compose_axis_rotation(asf.root.axis, orientation_rad);
  root_plan.axis_inverse = root_plan.axis.conjugate();
  root_plan.rest_offset = asf.root.position;
  layout.plans.push_back(root_plan);
  layout.amc_slot.emplace("root", 0);
  layout.values_per_frame = static_cast<int>(asf.root.order.size());

  // Depth-first, children in hierarchy order; each entry is (bone, parent joint).
  std::vector<std::pair<int, int>> stack;
  for (auto it = asf.root.children.rbegin(); it != asf.root.children.rend(); ++it) {
    stack.emplace_back(*it, 0);
  }
  while (!stack.empty()) {
    const auto [b, parent_joint] = stack.back();
    stack.pop_back();
    const AsfBone& bone = asf.bones[b];
    motion::Joint joint;
    joint.name = std::string(bone.name);
    joint.parent = parent_joint;
    if (bone.parent != kRootParent) {
      const AsfBone& parent = asf.bones[bone.parent];
      joint.offset = parent.direction * parent.length;
    }
    if (bone.has_translation()) {
      joint.channels = {ChannelType::kXposition, ChannelType::kYposition, ChannelType::kZposition};
    }
    if (bone.has_rotation()) add_rotation_channels(bone.dofs, joint.channels);
    if (bone.children.empty()) joint.end_site = Vector3d(bone.direction * bone.length);

    JointPlan plan;
    plan.joint = static_cast<int>(joints.size());
    plan.dofs = bone.dofs;
    plan.first_value = layout.values_per_frame;
    const double angles_rad[3] = {bone.axis_angles[0] * unit, bone.axis_angles[1] * unit,
                                  bone.axis_angles[2] * unit};
    plan.axis = compose_axis_rotation(bone.axis_order, angles_rad);
    plan.axis_inverse = plan.axis.conjugate();
    plan.rest_offset = joint.offset;
    if (!bone.dofs.empty())
      layout.amc_slot.emplace(bone.name, static_cast<int>(layout.plans.size()));
    layout.values_per_frame += static_cast<int>(bone.dofs.size());
    layout.plans.push_back(plan);
    joints.push_back(std::move(joint));

    for (auto it = bone.children.rbegin(); it != bone.children.rend(); ++it) {
      stack.emplace_back(*it, plan.joint);
    }
  }
  const std::vector<int> translated = layout.skeleton.translated_joints();
  for (std::size_t k = 0; k < translated.size(); ++k) {
    layout.plans[translated[k]].translated_slot = static_cast<int>(k);
  }
  return layout;
}

// --- AMC -------------------------------------------------------------------------------------

class AmcParser : public TextParser {
 public:
  AmcParser(std::string_view text, std::string_view file_name, const Layout& layout,
            double radians_per_unit)
      : TextParser(text, file_name), layout_(layout), radians_per_unit_(radians_per_unit) {}

  Result<motion::Clip> parse() {
    MOCARC_RETURN_IF_ERROR(check_text("AMC"));
    clip_.frame_time_s = kAmcFrameTimeS;
    clip_.joint_count = layout_.skeleton.joint_count();
    clip_.translated_joints = layout_.skeleton.translated_joints();
    values_.assign(layout_.values_per_frame, 0.0);
    seen_in_frame_.assign(layout_.plans.size(), -1);

    MOCARC_RETURN_IF_ERROR(parse_header());
    while (const std::vector<Token>* peeked = lines_.peek()) {
      const std::vector<Token>& line = *peeked;
      if (is_frame_number(line)) {
        MOCARC_RETURN_IF_ERROR(finish_frame());
        MOCARC_RETURN_IF_ERROR(start_frame(line[0]));
      } else {
        MOCARC_RETURN_IF_ERROR(bone_line(line));
      }
      lines_.consume();
    }
    if (!frame_open_) return fail_at(lines_.line_number(), 1, "AMC holds no frames");
    MOCARC_RETURN_IF_ERROR(finish_frame());
    clip_.frame_count = frames_;
    return std::move(clip_);
  }

 private:
  static bool is_frame_number(const std::vector<Token>& line) {
    if (line.size() != 1) return false;
    const std::string_view t = line[0].text;
    return std::all_of(t.begin(), t.end(), [](char c) { return c >= '0' && c <= '9'; });
  }

  // Markers before the first frame: :FULLY-SPECIFIED and the angle unit.
  Status parse_header() {
    while (const std::vector<Token>* peeked = lines_.peek()) {
      const std::vector<Token>& line = *peeked;
      if (is_frame_number(line)) return Status::success();
      const std::string key = lowercase(line[0].text);
      if (key == ":fully-specified") {
      } else if (key == ":degrees") {
        radians_per_unit_ = kRadiansPerDegree;
      } else if (key == ":radians") {
        radians_per_unit_ = 1.0;
      } else if (key[0] == ':') {
        return fail(line[0], "unknown AMC keyword " + quoted(line[0].text));
      } else {
        return fail(line[0],
                    "expected a frame number before bone values, found " + quoted(line[0].text));
      }
      if (line.size() > 1) {
        return fail(line[1],
                    "unexpected " + quoted(line[1].text) + " after " + quoted(line[0].text));
      }
      lines_.consume();
    }
    return Status::success();
  }

  Status start_frame(const Token& token) {
    long long number = 0;
    const auto [ptr, ec] =
        std::from_chars(token.text.data(), token.text.data() + token.text.size(), number);
    if (ec != std::errc() || ptr != token.text.data() + token.text.size()) {
      return fail(token, "frame number " + quoted(token.text) + " is out of range");
    }
    if (frames_ > 0 && number != frame_number_ + 1) {
      return fail(token, "frame number " + std::to_string(number) +
                             " is out of sequence (expected " + std::to_string(frame_number_ + 1) +
                             ")");
    }
    if (frames_ + 1 > ReadLimits::kMaxFrames ||
        (frames_ + 1) * static_cast<std::size_t>(layout_.values_per_frame) >
            ReadLimits::kMaxValues) {
      return fail(token, "more frames than the cap of " + std::to_string(ReadLimits::kMaxFrames) +
                             " frames or " + std::to_string(ReadLimits::kMaxValues) + " values");
    }
    if (frames_ == 1) reserve_frames(lines_.line_offset() - first_frame_offset_);
    if (frames_ == 0) first_frame_offset_ = lines_.line_offset();
    frame_number_ = number;
    frame_line_ = lines_.line_number();
    frame_column_ = token.column;
    frame_open_ = true;
    return Status::success();
  }

  Status bone_line(const std::vector<Token>& line) {
    if (!frame_open_) {
      return fail(line[0], "expected a frame number before bone values");
    }
    const auto it = layout_.amc_slot.find(line[0].text);
    if (it == layout_.amc_slot.end()) {
      const bool known = layout_.skeleton.find(line[0].text) >= 0;
      return fail(line[0],
                  known ? "bone " + quoted(line[0].text) + " has no degrees of freedom in the ASF"
                        : "unknown bone " + quoted(line[0].text));
    }
    const JointPlan& plan = layout_.plans[it->second];
    if (seen_in_frame_[it->second] == static_cast<long long>(frames_)) {
      return fail(line[0], "bone " + quoted(line[0].text) + " appears twice in frame " +
                               std::to_string(frame_number_));
    }
    seen_in_frame_[it->second] = static_cast<long long>(frames_);
    const std::size_t expected = plan.dofs.size();
    const std::size_t found = line.size() - 1;
    if (found != expected) {
      const Token& last = line.back();
      const long long column = found > expected
                                   ? line[1 + expected].column
                                   : last.column + static_cast<long long>(last.text.size());
      return fail(column, "expected " + std::to_string(expected) + " values for bone " +
                              quoted(line[0].text) + ", found " + std::to_string(found));
    }
    for (std::size_t i = 0; i < expected; ++i) {
      MOCARC_RETURN_IF_ERROR(number(line[1 + i], values_[plan.first_value + i]));
    }
    return Status::success();
  }

  // Checks that the open frame named every bone with dofs, then appends its pose to the clip.
  Status finish_frame() {
    if (!frame_open_) return Status::success();
    for (std::size_t s = 0; s < layout_.plans.size(); ++s) {
      const JointPlan& plan = layout_.plans[s];
      if (!plan.dofs.empty() && seen_in_frame_[s] != static_cast<long long>(frames_)) {
        return fail_at(frame_line_, frame_column_,
                       "frame " + std::to_string(frame_number_) + " has no values for bone " +
                           quoted(layout_.skeleton.joints[plan.joint].name));
      }
    }
    append_pose();
    ++frames_;
    frame_open_ = false;
    return Status::success();
  }

  // Frames of about the first frame's size fill the text: reserving for that many saves the
  // regrowth copies, and stays proportional to the text's size whatever the text holds.
  void reserve_frames(std::size_t first_frame_bytes) {
    const std::size_t estimate = std::min(
        ReadLimits::kMaxFrames, text_.size() / std::max<std::size_t>(first_frame_bytes, 1) + 1);
    clip_.rotations.reserve(estimate * clip_.joint_count);
    clip_.translations.reserve(estimate * clip_.translated_joints.size());
  }

  void append_pose() {
    const std::size_t first_rotation = clip_.rotations.size();
    clip_.rotations.resize(first_rotation + clip_.joint_count, Quaterniond::Identity());
    const std::size_t first_translation = clip_.translations.size();
    clip_.translations.resize(first_translation + clip_.translated_joints.size());
    for (const JointPlan& plan : layout_.plans) {
      Quaterniond dof_rotation = Quaterniond::Identity();  // M: first dof applies first
      Vector3d translation = Vector3d::Zero();
      bool translated_axis[3] = {false, false, false};
      for (std::size_t i = 0; i < plan.dofs.size(); ++i) {
        const int dof = plan.dofs[i];
        const double v = values_[plan.first_value + i];
        if (dof_is_rotation(dof)) {
          dof_rotation = axis_angle(dof_axis(dof), v * radians_per_unit_) * dof_rotation;
        } else {
          translation[dof_axis(dof)] = v;
          translated_axis[dof_axis(dof)] = true;
        }
      }
      // L = C * M * C^-1 (see the top of the file).
      clip_.rotations[first_rotation + plan.joint] =
          (plan.axis * dof_rotation * plan.axis_inverse).normalized();
      if (plan.translated_slot < 0) continue;
      Vector3d& out = clip_.translations[first_translation + plan.translated_slot];
      if (plan.is_root) {
        out = plan.rest_offset;
        for (int a = 0; a < 3; ++a) {
          if (translated_axis[a]) out[a] = translation[a];
        }
      } else {
        out = plan.rest_offset + plan.axis * translation;
      }
    }
  }

  const Layout& layout_;
  double radians_per_unit_;
  motion::Clip clip_;
  std::vector<double> values_;            // the open frame's values, AMC layout
  std::vector<long long> seen_in_frame_;  // per plan: the last frame index that named it
  std::size_t frames_ = 0;
  std::size_t first_frame_offset_ = 0;
  long long frame_number_ = 0;
  long long frame_line_ = 0;
  long long frame_column_ = 0;
  bool frame_open_ = false;
};

}  // namespace

Result<MotionFile> read_asf_amc(std::string_view asf_text, std::string_view asf_name,
                                std::string_view amc_text, std::string_view amc_name) {
  Result<AsfSkeleton> asf = AsfParser(asf_text, asf_name).parse();
  if (!asf) return asf.error();
  Layout layout = build_layout(*asf);
  const Status valid = layout.skeleton.validate();
  if (!valid) {
    return make_error(ErrorCode::kInvalidInput,
                      std::string(asf_name) + ": " + valid.error().message);
  }
  Result<motion::Clip> clip = AmcParser(amc_text, amc_name, layout, asf->radians_per_unit).parse();
  if (!clip) return clip.error();
  MotionFile file;
  file.source_channel_count = layout.values_per_frame;
  file.skeleton = std::move(layout.skeleton);
  file.clip = std::move(*clip);
  file.format = "asf-amc";
  return file;
}

Result<MotionFile> read_asf_amc_files(const std::string& asf_path, const std::string& amc_path) {
  Result<std::string> asf_text = read_file_text(asf_path);
  if (!asf_text) return asf_text.error();
  Result<std::string> amc_text = read_file_text(amc_path);
  if (!amc_text) return amc_text.error();
  return read_asf_amc(*asf_text, asf_path, *amc_text, amc_path);
}

}  // namespace mocarc::io
