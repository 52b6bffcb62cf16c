#include "io/bvh_reader.h"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "io/file_text.h"
#include "io/text/diagnostics.h"
#include "io/text/number.h"
#include "motion/pose_channels.h"
#include "motion/skeleton.h"

namespace mocarc::io {

namespace {

using motion::ChannelType;
using motion::Joint;
using motion::SkeletonLimits;
using text::hex_byte;
using text::NumberStatus;
using text::parse_number;
using text::quoted;

// Separators between tokens on one line. CR counts as one, so CRLF files need no special case.
inline bool is_line_space(char c) { return c == ' ' || c == '\t' || c == '\r'; }
inline bool is_space(char c) { return is_line_space(c) || c == '\n'; }
inline bool is_control(char c) {
  const auto u = static_cast<unsigned char>(c);
  return (u < 0x20 && c != '\t' && c != '\r' && c != '\n') || u == 0x7f;
}

bool equals_ignoring_case(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

std::optional<ChannelType> parse_channel(std::string_view token) {
  static constexpr ChannelType kAll[] = {ChannelType::kXposition, ChannelType::kYposition,
                                         ChannelType::kZposition, ChannelType::kXrotation,
                                         ChannelType::kYrotation, ChannelType::kZrotation};
  for (ChannelType c : kAll) {
    if (equals_ignoring_case(token, motion::channel_name(c))) return c;
  }
  return std::nullopt;
}

// One open block of the hierarchy: a joint, or the End Site of stack_joint.
struct OpenBlock {
  int joint = -1;
  bool end_site = false;
  const char* brace = nullptr;    // its '{', for "opened at line N"
  const char* keyword = nullptr;  // ROOT, JOINT or End
  bool has_offset = false;
  bool has_channels = false;
  int depth = 0;  // root 0, as Skeleton::validate counts
};

class BvhParser {
 public:
  BvhParser(std::string_view text, std::string_view file_name)
      : begin_(text.data()), end_(text.data() + text.size()), p_(begin_), file_name_(file_name) {}

  Result<MotionFile> parse();

 private:
  // --- positions and errors ---
  // Computed on demand (errors only), so that the fast path counts no lines.
  text::TextPosition locate(const char* where) const {
    return text::position_of({begin_, static_cast<std::size_t>(end_ - begin_)},
                             static_cast<std::size_t>(where - begin_));
  }
  std::string line_of(const char* where) const { return std::to_string(locate(where).line); }
  Error error_at(const char* where, const std::string& message) const {
    return text::error_at(file_name_, locate(where), message);
  }
  // A token that is not what the grammar wants here; control bytes are named as such.
  Error unexpected(std::string_view token, const std::string& expected) const {
    for (const char& c : token) {
      if (is_control(c)) {
        return error_at(&c, "unexpected control byte " + hex_byte(c) + " (binary data?) where " +
                                expected + " was expected");
      }
    }
    return error_at(token.data(), "expected " + expected + ", found " + quoted(token));
  }
  Error number_error(NumberStatus status, const char* first, const char* last,
                     const std::string& what) const;

  // --- lexing ---
  void skip_space() {
    while (p_ < end_ && is_space(*p_)) ++p_;
  }
  void skip_line_space() {
    while (p_ < end_ && is_line_space(*p_)) ++p_;
  }
  // The next token, across line ends; empty at the end of the text.
  std::string_view next_token() {
    skip_space();
    return take_token();
  }
  // The next token on the current line; empty at its end.
  std::string_view next_token_on_line() {
    skip_line_space();
    return take_token();
  }
  std::string_view take_token() {
    const char* start = p_;
    while (p_ < end_ && !is_space(*p_)) ++p_;
    return {start, static_cast<std::size_t>(p_ - start)};
  }
  // Parses `token` whole as a value within ReadLimits.
  Status token_number(std::string_view token, const std::string& what, double& value) const;

  // --- grammar ---
  Status parse_hierarchy();
  Status open_joint(const char* keyword_pos, std::string_view keyword, int parent, int depth);
  Status read_name(const char* keyword_pos, std::string_view keyword, std::string_view& name,
                   bool& brace_on_line);
  Status expect_open_brace(const std::string& what);
  Status parse_offset(const char* keyword_pos, OpenBlock& block);
  Status parse_channels(const char* keyword_pos, OpenBlock& block);
  Status close_block();
  Status parse_motion_header();
  Status parse_frames(MotionFile& file);
  std::string block_name(const OpenBlock& block) const {
    const std::string name = quoted(skeleton_.joints[block.joint].name);
    return block.end_site ? "the End Site of joint " + name : "joint " + name;
  }

  const char* begin_;
  const char* end_;
  const char* p_;
  std::string_view file_name_;

  motion::Skeleton skeleton_;
  std::vector<OpenBlock> stack_;
  std::unordered_map<std::string_view, const char*> name_positions_;
  const char* root_keyword_ = nullptr;
  const char* motion_keyword_ = nullptr;
  const char* frames_token_ = nullptr;
  std::size_t frame_count_ = 0;
  double frame_time_s_ = 0.0;
};

Error BvhParser::number_error(NumberStatus status, const char* first, const char* last,
                              const std::string& what) const {
  // Extend to the whole token so that the message shows what the file holds.
  const char* token_end = std::max(first, last);
  while (token_end < end_ && !is_space(*token_end)) ++token_end;
  const std::string_view token(first, static_cast<std::size_t>(token_end - first));
  switch (status) {
    case NumberStatus::kNotFinite:
      return error_at(first, what + " " + quoted(token) + " is not a finite number");
    case NumberStatus::kOverflow:
    case NumberStatus::kOutOfRange:
      return error_at(first, what + " " + quoted(token) + " is out of range (the limit is +-" +
                                 std::to_string(static_cast<long long>(ReadLimits::kMaxAbsValue)) +
                                 ")");
    default:
      for (const char* c = first; c < token_end; ++c) {
        if (is_control(*c)) {
          return error_at(c,
                          "unexpected control byte " + hex_byte(*c) + " (binary data?) in " + what);
        }
      }
      if (token.empty()) return error_at(first, "expected " + what + ", found the end of the file");
      return error_at(first, "malformed number " + quoted(token) + " for " + what);
  }
}

Status BvhParser::token_number(std::string_view token, const std::string& what,
                               double& value) const {
  const char* last = nullptr;
  const char* token_end = token.data() + token.size();
  NumberStatus status = parse_number(token.data(), token_end, value, &last);
  if (status == NumberStatus::kOk && last != token_end) status = NumberStatus::kMalformed;
  if (status != NumberStatus::kOk) return number_error(status, token.data(), last, what);
  return Status::success();
}

Result<MotionFile> BvhParser::parse() {
  if (begin_ == end_) return error_at(begin_, "empty file");
  // A UTF-8 byte order mark, as some Windows tools write.
  if (end_ - begin_ >= 3 && std::memcmp(begin_, "\xEF\xBB\xBF", 3) == 0) p_ += 3;
  const std::string_view first = next_token();
  if (first.empty()) return error_at(p_, "empty file (only white space)");
  if (first != "HIERARCHY") return unexpected(first, "'HIERARCHY' at the start of a BVH file");

  MOCARC_RETURN_IF_ERROR(parse_hierarchy());
  if (Status valid = skeleton_.validate(); !valid) {
    return error_at(root_keyword_, valid.error().message);
  }
  MOCARC_RETURN_IF_ERROR(parse_motion_header());

  MotionFile file;
  file.format = "bvh";
  file.source_channel_count = skeleton_.channel_count();
  MOCARC_RETURN_IF_ERROR(parse_frames(file));
  file.skeleton = std::move(skeleton_);
  return file;
}

Status BvhParser::parse_hierarchy() {
  for (;;) {
    const std::string_view token = next_token();
    const char* at = token.data();
    if (token.empty()) {
      if (!stack_.empty()) {
        return error_at(p_, "end of file inside " + block_name(stack_.back()) +
                                " (opened at line " + line_of(stack_.back().brace) +
                                "): missing '}'");
      }
      if (skeleton_.joints.empty()) return error_at(p_, "end of file: the HIERARCHY has no ROOT");
      return error_at(p_, "end of file: missing MOTION section");
    }
    if (stack_.empty()) {
      if (token == "ROOT") {
        if (!skeleton_.joints.empty()) {
          return error_at(at, "a second ROOT (the first is at line " + line_of(root_keyword_) +
                                  "); only one skeleton per file is supported");
        }
        root_keyword_ = at;
        MOCARC_RETURN_IF_ERROR(open_joint(at, token, -1, 0));
      } else if (token == "MOTION") {
        if (skeleton_.joints.empty())
          return error_at(at, "MOTION before any ROOT: the HIERARCHY is empty");
        motion_keyword_ = at;
        return Status::success();
      } else if (token == "}") {
        return error_at(at, "unbalanced '}': no joint is open");
      } else {
        return unexpected(token, skeleton_.joints.empty() ? "'ROOT'" : "'MOTION'");
      }
      continue;
    }

    OpenBlock& block = stack_.back();
    if (token == "}") {
      MOCARC_RETURN_IF_ERROR(close_block());
    } else if (token == "OFFSET") {
      MOCARC_RETURN_IF_ERROR(parse_offset(at, block));
    } else if (token == "CHANNELS" && !block.end_site) {
      MOCARC_RETURN_IF_ERROR(parse_channels(at, block));
    } else if (token == "JOINT" && !block.end_site) {
      MOCARC_RETURN_IF_ERROR(open_joint(at, token, block.joint, block.depth + 1));
    } else if (token == "End" && !block.end_site) {
      const std::string_view site = next_token_on_line();
      if (!equals_ignoring_case(site, "Site")) {
        return site.empty() ? error_at(p_, "expected 'Site' after 'End'")
                            : unexpected(site, "'Site' after 'End'");
      }
      Joint& joint = skeleton_.joints[block.joint];
      if (joint.end_site) {
        return error_at(at, "joint " + quoted(joint.name) + " has a second End Site");
      }
      joint.end_site = Eigen::Vector3d::Zero();
      const int joint_index = block.joint;
      const int depth = block.depth;
      MOCARC_RETURN_IF_ERROR(expect_open_brace("'{' after End Site"));
      stack_.push_back(OpenBlock{joint_index, true, p_ - 1, at, false, false, depth});
    } else if (token == "MOTION") {
      return error_at(at, "MOTION inside " + block_name(block) + " (opened at line " +
                              line_of(block.brace) + "): missing '}'");
    } else if (token == "ROOT") {
      return error_at(at, "ROOT inside " + block_name(block) + "; only one ROOT is supported");
    } else {
      return unexpected(token, block.end_site ? "OFFSET or '}' in an End Site"
                                              : "OFFSET, CHANNELS, JOINT, End Site or '}'");
    }
  }
}

Status BvhParser::open_joint(const char* keyword_pos, std::string_view keyword, int parent,
                             int depth) {
  if (skeleton_.joint_count() >= SkeletonLimits::kMaxJoints) {
    return error_at(keyword_pos, "more than " + std::to_string(SkeletonLimits::kMaxJoints) +
                                     " joints, over the limit");
  }
  if (depth > SkeletonLimits::kMaxDepth) {
    return error_at(keyword_pos, "hierarchy deeper than " +
                                     std::to_string(SkeletonLimits::kMaxDepth) +
                                     " levels, over the limit");
  }
  std::string_view name;
  bool brace_on_line = false;
  MOCARC_RETURN_IF_ERROR(read_name(keyword_pos, keyword, name, brace_on_line));
  const auto [it, inserted] = name_positions_.emplace(name, name.data());
  if (!inserted) {
    return error_at(name.data(), "duplicate joint name " + quoted(name) + " (first at line " +
                                     line_of(it->second) + ")");
  }
  Joint joint;
  joint.name = std::string(name);
  joint.parent = parent;
  skeleton_.joints.push_back(std::move(joint));
  if (!brace_on_line) {
    MOCARC_RETURN_IF_ERROR(
        expect_open_brace("'{' after " + std::string(keyword) + " " + quoted(name)));
  }
  stack_.push_back(
      OpenBlock{skeleton_.joint_count() - 1, false, p_ - 1, keyword_pos, false, false, depth});
  return Status::success();
}

// A joint's name is the rest of its line, trimmed, so that names may hold spaces.
Status BvhParser::read_name(const char* keyword_pos, std::string_view keyword,
                            std::string_view& name, bool& brace_on_line) {
  skip_line_space();
  const char* start = p_;
  const char* line_end = std::find(p_, end_, '\n');
  const char* stop = line_end;
  while (stop > start && is_line_space(stop[-1])) --stop;
  // "JOINT Spine {" as a few exporters write it.
  if (stop - start >= 2 && stop[-1] == '{' && is_line_space(stop[-2])) {
    brace_on_line = true;
    --stop;
    while (stop > start && is_line_space(stop[-1])) --stop;
  }
  p_ = line_end;
  name = std::string_view(start, static_cast<std::size_t>(stop - start));
  if (name.empty() || name == "{") {
    return error_at(keyword_pos, std::string(keyword) + " without a joint name");
  }
  if (name.size() > static_cast<std::size_t>(SkeletonLimits::kMaxNameLength)) {
    return error_at(start, "joint name is " + std::to_string(name.size()) +
                               " bytes long, over the limit of " +
                               std::to_string(SkeletonLimits::kMaxNameLength));
  }
  for (const char& c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      return error_at(&c, "control byte " + hex_byte(c) + " in joint name " + quoted(name));
    }
    // A brace would end the name when the file is written again ("JOINT Sit {" then "{").
    if (c == '{' || c == '}') {
      return error_at(&c, std::string("'") + c + "' in joint name " + quoted(name));
    }
  }
  return Status::success();
}

Status BvhParser::expect_open_brace(const std::string& what) {
  const std::string_view token = next_token();
  if (token == "{") return Status::success();
  if (token.empty()) return error_at(p_, "expected " + what + ", found the end of the file");
  return unexpected(token, what);
}

Status BvhParser::parse_offset(const char* keyword_pos, OpenBlock& block) {
  if (block.has_offset) return error_at(keyword_pos, "second OFFSET in " + block_name(block));
  block.has_offset = true;
  Eigen::Vector3d offset;
  for (int a = 0; a < 3; ++a) {
    const std::string_view token = next_token_on_line();
    if (token.empty()) {
      return error_at(p_, "OFFSET needs 3 numbers, found " + std::to_string(a));
    }
    MOCARC_RETURN_IF_ERROR(token_number(token, "OFFSET value", offset[a]));
  }
  if (const std::string_view extra = next_token_on_line(); !extra.empty()) {
    return error_at(extra.data(), "OFFSET has more than 3 numbers");
  }
  Joint& joint = skeleton_.joints[block.joint];
  if (block.end_site) {
    joint.end_site = offset;
  } else {
    joint.offset = offset;
  }
  return Status::success();
}

Status BvhParser::parse_channels(const char* keyword_pos, OpenBlock& block) {
  Joint& joint = skeleton_.joints[block.joint];
  if (block.has_channels) {
    return error_at(keyword_pos, "second CHANNELS line in joint " + quoted(joint.name));
  }
  block.has_channels = true;
  const std::string_view count_token = next_token_on_line();
  if (count_token.empty()) return error_at(p_, "CHANNELS needs a channel count");
  int count = 0;
  const char* count_end = count_token.data() + count_token.size();
  const auto [last, ec] = std::from_chars(count_token.data(), count_end, count);
  if (!count_token.empty() && count_token[0] == '-' && ec == std::errc{} && last == count_end) {
    return error_at(count_token.data(), "negative CHANNELS count " + quoted(count_token));
  }
  if (ec == std::errc::result_out_of_range ||
      (ec == std::errc{} && last == count_end && count > SkeletonLimits::kMaxChannelsPerJoint)) {
    return error_at(count_token.data(), "CHANNELS count " + quoted(count_token) +
                                            " is more than the " +
                                            std::to_string(SkeletonLimits::kMaxChannelsPerJoint) +
                                            " channels a joint can have");
  }
  if (ec != std::errc{} || last != count_end) return unexpected(count_token, "a CHANNELS count");

  bool seen[6] = {false, false, false, false, false, false};
  for (int i = 0;; ++i) {
    const std::string_view token = next_token_on_line();
    if (token.empty()) {
      if (i < count) {
        return error_at(p_, "CHANNELS says " + std::to_string(count) + " channels but lists " +
                                std::to_string(i));
      }
      break;
    }
    if (i >= count) {
      return error_at(token.data(),
                      "CHANNELS says " + std::to_string(count) + " channels but lists more");
    }
    const std::optional<ChannelType> channel = parse_channel(token);
    if (!channel) {
      bool has_control = false;
      for (char c : token) has_control = has_control || is_control(c);
      if (has_control) return unexpected(token, "a channel name");
      return error_at(token.data(), "unknown channel name " + quoted(token) +
                                        " (expected Xposition ... Zrotation)");
    }
    const int index = static_cast<int>(*channel);
    if (seen[index] && motion::is_rotation(*channel)) {
      // As in "Zrotation Xrotation Zrotation": Euler orders need three distinct axes.
      return error_at(token.data(), "joint " + quoted(joint.name) + " repeats the " +
                                        std::string(1, "XYZ"[motion::channel_axis(*channel)]) +
                                        " rotation axis; only rotation orders of distinct axes "
                                        "are supported");
    }
    if (seen[index]) {
      return error_at(token.data(), "joint " + quoted(joint.name) + " lists channel " +
                                        motion::channel_name(*channel) + " twice");
    }
    seen[index] = true;
    joint.channels.push_back(*channel);
  }
  return Status::success();
}

Status BvhParser::close_block() {
  const OpenBlock block = stack_.back();
  if (!block.has_offset) {
    return error_at(
        p_ - 1, block_name(block) + " (opened at line " + line_of(block.brace) + ") has no OFFSET");
  }
  stack_.pop_back();
  return Status::success();
}

Status BvhParser::parse_motion_header() {
  // "Frames: N" (also "Frames:N").
  std::string_view token = next_token();
  std::string_view count_text;
  if (token.size() >= 7 && equals_ignoring_case(token.substr(0, 7), "Frames:")) {
    count_text = token.substr(7);
    if (count_text.empty()) count_text = next_token_on_line();
  } else {
    if (token.empty())
      return error_at(p_, "expected 'Frames:' after MOTION, found the end of the file");
    return unexpected(token, "'Frames:' after MOTION");
  }
  if (count_text.empty()) return error_at(p_, "'Frames:' needs a frame count");
  frames_token_ = count_text.data();
  const char* count_end = count_text.data() + count_text.size();
  if (count_text[0] == '-') {
    return error_at(frames_token_, "negative frame count " + quoted(count_text));
  }
  std::uint64_t count = 0;
  const auto [last, ec] = std::from_chars(count_text.data(), count_end, count);
  if (ec == std::errc::result_out_of_range ||
      (ec == std::errc{} && last == count_end && count > ReadLimits::kMaxFrames)) {
    return error_at(frames_token_, "frame count " + quoted(count_text) + " is over the limit of " +
                                       std::to_string(ReadLimits::kMaxFrames));
  }
  if (ec != std::errc{} || last != count_end) return unexpected(count_text, "a frame count");
  frame_count_ = static_cast<std::size_t>(count);
  if (const std::string_view extra = next_token_on_line(); !extra.empty()) {
    return unexpected(extra, "the end of the 'Frames:' line");
  }

  // "Frame Time: T" (also "Frame Time:T").
  token = next_token();
  if (token != "Frame") {
    if (token.empty()) return error_at(p_, "expected 'Frame Time:', found the end of the file");
    return unexpected(token, "'Frame Time:'");
  }
  token = next_token_on_line();
  std::string_view time_text;
  if (token.size() >= 5 && equals_ignoring_case(token.substr(0, 5), "Time:")) {
    time_text = token.substr(5);
    if (time_text.empty()) time_text = next_token_on_line();
  } else {
    if (token.empty()) return error_at(p_, "expected 'Time:' after 'Frame'");
    return unexpected(token, "'Time:' after 'Frame'");
  }
  if (time_text.empty()) return error_at(p_, "'Frame Time:' needs a number of seconds");
  MOCARC_RETURN_IF_ERROR(token_number(time_text, "frame time", frame_time_s_));
  if (!(frame_time_s_ > 0.0)) {
    return error_at(time_text.data(), "frame time " + quoted(time_text) + " must be positive");
  }
  if (const std::string_view extra = next_token_on_line(); !extra.empty()) {
    return unexpected(extra, "the end of the 'Frame Time:' line");
  }
  return Status::success();
}

// The MOTION rows: one pass over the text, std::from_chars, no allocation per line.
Status BvhParser::parse_frames(MotionFile& file) {
  const motion::PoseChannels channels(skeleton_);
  const std::size_t channel_count = static_cast<std::size_t>(channels.channel_count());
  const std::size_t joint_count = static_cast<std::size_t>(skeleton_.joint_count());

  motion::Clip& clip = file.clip;
  clip.frame_time_s = frame_time_s_;
  clip.joint_count = skeleton_.joint_count();
  clip.translated_joints = skeleton_.translated_joints();
  const std::size_t translated_count = clip.translated_joints.size();

  const std::size_t frames = frame_count_;
  if (frames > 0 && channel_count == 0) {
    return error_at(frames_token_, "Frames: says " + std::to_string(frames) +
                                       " but the hierarchy has no channels");
  }
  // frames <= 1e7 and channels <= 6 * 1024, so these products cannot overflow.
  if (frames * channel_count > ReadLimits::kMaxValues) {
    return error_at(frames_token_,
                    std::to_string(frames) + " frames of " + std::to_string(channel_count) +
                        " channels are " + std::to_string(frames * channel_count) +
                        " values, over the limit of " + std::to_string(ReadLimits::kMaxValues));
  }
  const std::size_t clip_values_per_frame = 4 * joint_count + 3 * translated_count;
  if (frames * clip_values_per_frame > ReadLimits::kMaxValues) {
    return error_at(frames_token_,
                    std::to_string(frames) + " frames of " + std::to_string(joint_count) +
                        " joints would need more than " + std::to_string(ReadLimits::kMaxValues) +
                        " values in memory, over the limit");
  }
  // Every value takes at least one digit and one separator, so the text left bounds the rows it
  // can hold; a count beyond that is an error found below, and must not size an allocation.
  const std::size_t remaining = static_cast<std::size_t>(end_ - p_);
  const bool plausible = frames * channel_count <= (remaining + 1) / 2;
  if (plausible) {
    clip.rotations.reserve(frames * joint_count);
    clip.translations.reserve(frames * translated_count);
  }

  std::vector<double> row(channel_count);
  motion::PoseChannels::AnchorFinder anchors(channels);
  const char* p = p_;
  const char* const end = end_;
  // Past the end of the "Frame Time:" line.
  while (p < end && *p != '\n') ++p;
  std::size_t f = 0;
  for (;;) {
    while (p < end && is_space(*p)) ++p;  // blank lines between rows are harmless
    if (p == end) break;
    if (f == frames) {
      return error_at(p, "more data lines than the " + std::to_string(frames) +
                             " frames that 'Frames:' (line " + line_of(frames_token_) +
                             ") announces");
    }
    for (std::size_t c = 0; c < channel_count; ++c) {
      if (c > 0) {
        while (p < end && is_line_space(*p)) ++p;
      }
      if (p == end || *p == '\n') {
        return error_at(p, "expected " + std::to_string(channel_count) + " values in frame " +
                               std::to_string(f) + ", found " + std::to_string(c));
      }
      const char* last = nullptr;
      NumberStatus status = parse_number(p, end, row[c], &last);
      if (status == NumberStatus::kOk && last < end && !is_space(*last)) {
        status = NumberStatus::kMalformed;
      }
      if (status != NumberStatus::kOk) {
        return number_error(status, p, last, "channel value");
      }
      p = last;
    }
    while (p < end && is_line_space(*p)) ++p;
    if (p < end && *p != '\n') {
      std::size_t extra = 0;
      for (const char* q = p; q < end && *q != '\n';) {
        ++extra;
        while (q < end && !is_space(*q)) ++q;
        while (q < end && is_line_space(*q)) ++q;
      }
      return error_at(p, "expected " + std::to_string(channel_count) + " values in frame " +
                             std::to_string(f) + ", found " +
                             std::to_string(channel_count + extra));
    }
    if (plausible) {
      clip.rotations.resize((f + 1) * joint_count);
      clip.translations.resize((f + 1) * translated_count);
      channels.to_clip(row.data(), clip, f);
      anchors.add_row(row.data());
    }
    ++f;
  }
  if (f < frames) {
    return error_at(p, "expected " + std::to_string(frames) + " frames ('Frames:' on line " +
                           line_of(frames_token_) + "), found " + std::to_string(f) +
                           " data lines");
  }
  clip.frame_count = f;
  clip.euler_anchors = anchors.take();
  return Status::success();
}

}  // namespace

Result<MotionFile> read_bvh(std::string_view text, std::string_view file_name) {
  BvhParser parser(text, file_name);
  return parser.parse();
}

Result<MotionFile> read_bvh_file(const std::string& path) {
  Result<std::string> text = read_file_text(path);
  if (!text) return text.error();
  return read_bvh(*text, path);
}

}  // namespace mocarc::io
