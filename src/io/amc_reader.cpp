#include "io/amc_reader.h"

#include <algorithm>
#include <charconv>
#include <cstddef>
#include <string>
#include <vector>

#include "io/motion_file.h"
#include "io/text/diagnostics.h"
#include "io/text/line_parser.h"

namespace mocarc::io::acclaim {

namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;
using text::lowercase;
using text::quoted;
using text::Token;

class AmcParser : public text::LineParser {
 public:
  AmcParser(std::string_view text, std::string_view file_name, const Layout& layout,
            double radians_per_unit)
      : LineParser(text, file_name), layout_(layout), radians_per_unit_(radians_per_unit) {}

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

Result<motion::Clip> read_amc(std::string_view text, std::string_view file_name,
                              const Layout& layout, double radians_per_unit) {
  return AmcParser(text, file_name, layout, radians_per_unit).parse();
}

}  // namespace mocarc::io::acclaim
