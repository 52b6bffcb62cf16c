#include "io/bvh_writer.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <vector>

#include "motion/pose_channels.h"

namespace mocarc::io {

namespace {

using motion::Joint;
using motion::Skeleton;

// Shortest text that parses back to exactly `value` (offsets, translations, frame time).
void append_exact(std::string& out, double value) {
  if (value == 0.0) value = 0.0;  // no "-0"
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out.append(buffer, ec == std::errc{} ? end : buffer);
}

// Angles in degrees with 6 decimals: an error of at most 5e-7 degrees (9e-9 rad) per angle,
// far under 1e-6 of any angle range, with short lines. Trailing zeros are dropped.
void append_angle(std::string& out, double degrees) {
  char buffer[64];
  const auto [end, ec] =
      std::to_chars(buffer, buffer + sizeof(buffer), degrees, std::chars_format::fixed, 6);
  if (ec != std::errc{}) {  // only for |degrees| beyond 1e50, which no reader accepts anyway
    append_exact(out, degrees);
    return;
  }
  const char* last = end;
  while (last[-1] == '0') --last;
  if (last[-1] == '.') --last;
  std::string_view text(buffer, static_cast<std::size_t>(last - buffer));
  if (text == "-0") text = "0";
  out.append(text);
}

void append_indent(std::string& out, int depth) {
  out.append(static_cast<std::size_t>(depth), '\t');
}

void append_offset(std::string& out, int depth, const Eigen::Vector3d& offset) {
  append_indent(out, depth);
  out += "OFFSET";
  for (int a = 0; a < 3; ++a) {
    out += ' ';
    append_exact(out, offset[a]);
  }
  out += '\n';
}

// The hierarchy in the conventional layout: one keyword per line, tabs, OFFSET then CHANNELS
// (three.js requires that order), children in joint order, End Site last. Iterative, like the
// reader, so that depth costs no stack.
void append_hierarchy(std::string& out, const Skeleton& skeleton) {
  const int joint_count = skeleton.joint_count();
  std::vector<std::vector<int>> children(static_cast<std::size_t>(joint_count));
  for (int j = 0; j < joint_count; ++j) {
    const int parent = skeleton.joints[j].parent;
    if (parent >= 0 && parent < joint_count) children[parent].push_back(j);
  }
  out += "HIERARCHY\n";
  struct Frame {
    int joint;
    std::size_t next_child;
  };
  std::vector<Frame> stack;
  for (int root = 0; root < joint_count; ++root) {
    if (skeleton.joints[root].parent >= 0) continue;
    stack.push_back({root, 0});
    bool opening = true;
    while (!stack.empty()) {
      Frame& top = stack.back();
      const Joint& joint = skeleton.joints[top.joint];
      const int depth = static_cast<int>(stack.size()) - 1;
      if (opening) {
        append_indent(out, depth);
        out += joint.parent < 0 ? "ROOT " : "JOINT ";
        out += joint.name;
        out += '\n';
        append_indent(out, depth);
        out += "{\n";
        append_offset(out, depth + 1, joint.offset);
        append_indent(out, depth + 1);
        out += "CHANNELS ";
        out += std::to_string(joint.channels.size());
        for (motion::ChannelType c : joint.channels) {
          out += ' ';
          out += motion::channel_name(c);
        }
        out += '\n';
        opening = false;
      }
      const std::vector<int>& kids = children[top.joint];
      if (top.next_child < kids.size()) {
        const int child = kids[top.next_child++];
        stack.push_back({child, 0});
        opening = true;
        continue;
      }
      if (joint.end_site) {
        append_indent(out, depth + 1);
        out += "End Site\n";
        append_indent(out, depth + 1);
        out += "{\n";
        append_offset(out, depth + 2, *joint.end_site);
        append_indent(out, depth + 1);
        out += "}\n";
      }
      append_indent(out, depth);
      out += "}\n";
      stack.pop_back();
    }
  }
}

// Writes the file in pieces of about `flush_bytes` to `sink`, so that a long clip needs no
// second copy of the text.
template <typename Sink>
void write_bvh_text(const Skeleton& skeleton, const motion::Clip& clip,
                    std::span<const double> rows, std::size_t flush_bytes, Sink&& sink) {
  std::string out;
  append_bvh_head(out, skeleton, clip.frame_count, clip.frame_time_s);
  const motion::PoseChannels channels(skeleton);
  constexpr std::size_t kFramesPerPiece = 64;
  for (std::size_t f = 0; f < clip.frame_count; f += kFramesPerPiece) {
    append_bvh_frames(out, channels, clip, f, std::min(clip.frame_count, f + kFramesPerPiece),
                      rows);
    if (out.size() >= flush_bytes) {
      sink(out);
      out.clear();
    }
  }
  sink(out);
}

}  // namespace

void append_bvh_head(std::string& out, const Skeleton& skeleton, std::size_t frame_count,
                     double frame_time_s) {
  append_hierarchy(out, skeleton);
  out += "MOTION\nFrames: ";
  out += std::to_string(frame_count);
  out += "\nFrame Time: ";
  append_exact(out, frame_time_s);
  out += '\n';
}

void append_bvh_frames(std::string& out, const motion::PoseChannels& channels,
                       const motion::Clip& clip, std::size_t begin, std::size_t end,
                       std::span<const double> rows) {
  const Skeleton& skeleton = channels.skeleton();
  const std::size_t channel_count = static_cast<std::size_t>(channels.channel_count());
  std::vector<bool> is_rotation;
  is_rotation.reserve(channel_count);
  for (const Joint& joint : skeleton.joints) {
    for (motion::ChannelType c : joint.channels) is_rotation.push_back(motion::is_rotation(c));
  }
  motion::ChannelRows source(channels, clip, rows);
  for (std::size_t f = begin; f < end; ++f) {
    const double* row = source.row(f);
    for (std::size_t c = 0; c < channel_count; ++c) {
      if (c > 0) out += ' ';
      if (is_rotation[c]) {
        append_angle(out, row[c]);
      } else {
        append_exact(out, row[c]);
      }
    }
    out += '\n';
  }
}

void write_bvh(std::ostream& out, const Skeleton& skeleton, const motion::Clip& clip) {
  write_bvh(out, skeleton, clip, {});
}

void write_bvh(std::ostream& out, const Skeleton& skeleton, const motion::Clip& clip,
               std::span<const double> rows) {
  write_bvh_text(skeleton, clip, rows, std::size_t{1} << 20, [&out](const std::string& text) {
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
  });
}

std::string write_bvh(const Skeleton& skeleton, const motion::Clip& clip) {
  std::string result;
  write_bvh_text(skeleton, clip, {}, std::size_t{1} << 20,
                 [&result](const std::string& text) { result += text; });
  return result;
}

}  // namespace mocarc::io
