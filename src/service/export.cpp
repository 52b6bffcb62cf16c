#include "service/export.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "io/bvh_writer.h"
#include "motion/kinematics.h"
#include "motion/pose_channels.h"
#include "service/npy_export.h"

namespace mocarc::service {

Result<ExportFormat> parse_export_format(std::string_view name) {
  if (name == "bvh") return ExportFormat::kBvh;
  if (name == "csv") return ExportFormat::kCsv;
  if (name == "json") return ExportFormat::kJson;
  if (name == "npy") return ExportFormat::kNpy;
  return make_error(ErrorCode::kUsage,
                    "unknown format '" + std::string(name) + "' (use bvh, csv, json or npy)");
}

namespace {

// Where TextOut hands its text: a stream, or the end of a string.
using TextSink = std::function<void(std::string_view)>;

TextSink append_to(std::string& out) {
  return [&out](std::string_view text) { out.append(text); };
}
TextSink write_to(std::ostream& out) {
  return [&out](std::string_view text) {
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
  };
}

// Text is built in a fixed buffer and handed to the sink whenever it fills: the sink sees few
// large pieces, and nothing grows or is copied as it grows. Numbers are written straight into
// the buffer (a one-second JSON range holds tens of thousands of them).
class TextOut {
 public:
  explicit TextOut(TextSink sink)
      : sink_(std::move(sink)), buffer_(new char[kBufferBytes]), next_(buffer_.get()) {}
  TextOut(const TextOut&) = delete;
  TextOut& operator=(const TextOut&) = delete;
  ~TextOut() { flush(); }

  void put(char ch) {
    room(1);
    *next_++ = ch;
  }
  void put(std::string_view text) {
    if (text.size() > kNumberBytes) {
      flush();
      sink_(text);
      return;
    }
    room(text.size());
    next_ = std::copy(text.begin(), text.end(), next_);
  }
  // Shortest text that reads back to the same double.
  void number(double v) {
    room(kNumberBytes);
    next_ = std::to_chars(next_, next_ + kNumberBytes, v).ptr;
  }
  // JSON has no NaN or infinity: they are written as null.
  void json_number(double v) {
    if (std::isfinite(v)) {
      number(v);
    } else {
      put("null");
    }
  }
  // A decoded value with 6 decimals, as the BVH writer writes angles: at most 5e-7 from the
  // decoded double, far inside any error target the archive keeps, in half the text of the
  // shortest exact form and a tenth of its time. Trailing zeros are dropped and -0 is 0. A value
  // beyond a double's exact integers at that scale, NaN or infinity is written shortest (NaN and
  // infinity as "nan", "inf").
  void fixed6(double v) {
    const double scaled = v * 1e6;
    if (!(std::abs(scaled) < 9e15)) {
      number(v);
      return;
    }
    room(kNumberBytes);
    // A local cursor: stores through a char* could alias the member, which the compiler would
    // then reload and store again around every digit.
    char* p = next_;
    const bool negative = scaled < 0;
    const auto units = static_cast<std::uint64_t>((negative ? -scaled : scaled) + 0.5);
    if (negative && units != 0) *p++ = '-';
    p = std::to_chars(p, p + kNumberBytes, units / 1000000).ptr;
    const auto fraction = static_cast<unsigned>(units % 1000000);
    if (fraction != 0) {
      // Six digits, two at a time, then the trailing zeros taken off again.
      *p = '.';
      std::memcpy(p + 1, kDigitPairs + 2 * (fraction / 10000), 2);
      std::memcpy(p + 3, kDigitPairs + 2 * (fraction / 100 % 100), 2);
      std::memcpy(p + 5, kDigitPairs + 2 * (fraction % 100), 2);
      p += 7;
      while (p[-1] == '0') --p;
    }
    next_ = p;
  }
  // fixed6 for JSON, which has no NaN or infinity: they are written as null.
  void json_fixed6(double v) {
    if (std::isfinite(v)) {
      fixed6(v);
    } else {
      put("null");
    }
  }
  void integer(std::int64_t v) {
    room(kNumberBytes);
    next_ = std::to_chars(next_, next_ + kNumberBytes, v).ptr;
  }
  // A JSON string; bytes that are not UTF-8 (names come from files) become U+FFFD.
  void json_string(const std::string& s) {
    put(nlohmann::json(s).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  }
  void json_vector(const Eigen::Vector3d& v) {
    put('[');
    json_number(v.x());
    put(',');
    json_number(v.y());
    put(',');
    json_number(v.z());
    put(']');
  }
  void flush() {
    if (next_ != buffer_.get())
      sink_({buffer_.get(), static_cast<std::size_t>(next_ - buffer_.get())});
    next_ = buffer_.get();
  }

 private:
  static constexpr std::size_t kBufferBytes = std::size_t{64} << 10;
  static constexpr std::size_t kNumberBytes = 40;  // the longest number with its sign
  static constexpr char kDigitPairs[] =
      "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
      "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
      "8081828384858687888990919293949596979899";

  void room(std::size_t n) {
    if (static_cast<std::size_t>(buffer_.get() + kBufferBytes - next_) < n) flush();
  }

  TextSink sink_;
  std::unique_ptr<char[]> buffer_;  // not zero-filled: only what is written is read
  char* next_;
};

// The CSV column line.
void csv_head(TextOut& out, const motion::Skeleton& skeleton) {
  out.put("frame");
  for (const motion::Joint& j : skeleton.joints) {
    for (motion::ChannelType c : j.channels) {
      out.put(',');
      out.put(j.name);
      out.put('.');
      out.put(motion::channel_name(c));
    }
  }
  out.put('\n');
}

// Channel values with 6 decimals (fixed6), as BVH and JSON write them.
void csv_frames(TextOut& out, const motion::PoseChannels& channels, const motion::Clip& clip,
                std::int64_t clip_first, std::size_t begin, std::size_t end,
                std::span<const double> given_rows) {
  motion::ChannelRows rows(channels, clip, given_rows);
  const int n = channels.channel_count();
  for (std::size_t f = begin; f < end; ++f) {
    out.integer(clip_first + static_cast<std::int64_t>(f));
    const double* row = rows.row(f);
    for (int c = 0; c < n; ++c) {
      out.put(',');
      out.fixed6(row[c]);
    }
    out.put('\n');
  }
}

// Written directly rather than through a JSON document: a one-second range holds tens of
// thousands of numbers, and a document node for each costs more than decoding them. Keys are
// in alphabetical order. Per-frame values have 6 decimals (json_fixed6); the skeleton's
// offsets and the frame time are exact.
void json_head(TextOut& out, double frame_time_s, std::int64_t first_frame,
               std::int64_t frame_count) {
  out.put("{\"first_frame\":");
  out.integer(first_frame);
  out.put(",\"frame_count\":");
  out.integer(frame_count);
  out.put(",\"frame_time_s\":");
  out.json_number(frame_time_s);
  out.put(",\"frames\":[");
}

// Frames after the range's first are preceded by a comma.
void json_frames(TextOut& out, const motion::PoseChannels& channels, const motion::Clip& clip,
                 std::int64_t clip_first, std::int64_t range_first, std::size_t begin,
                 std::size_t end, std::span<const double> given_rows) {
  motion::ChannelRows rows(channels, clip, given_rows);
  const motion::ForwardKinematics fk(channels.skeleton());  // one per call: it keeps scratch
  std::vector<Eigen::Vector3d> points(fk.point_count());
  const int n = channels.channel_count();
  for (std::size_t f = begin; f < end; ++f) {
    const std::int64_t index = clip_first + static_cast<std::int64_t>(f);
    if (index > range_first) out.put(',');
    out.put("{\"channels\":[");
    const double* row = rows.row(f);
    for (int c = 0; c < n; ++c) {
      if (c > 0) out.put(',');
      out.json_fixed6(row[c]);
    }
    out.put("],\"index\":");
    out.integer(index);
    out.put(",\"positions\":[");
    fk.positions(clip, f, points.data());
    for (std::size_t p = 0; p < points.size(); ++p) {
      if (p > 0) out.put(',');
      out.put('[');
      out.json_fixed6(points[p].x());
      out.put(',');
      out.json_fixed6(points[p].y());
      out.put(',');
      out.json_fixed6(points[p].z());
      out.put(']');
    }
    out.put("]}");
  }
}

void json_tail(TextOut& out, const motion::Skeleton& skeleton) {
  out.put("],\"points\":\"joints in order, then End Sites in joint order\",\"skeleton\":{");
  out.put("\"joints\":[");
  for (std::size_t i = 0; i < skeleton.joints.size(); ++i) {
    const motion::Joint& j = skeleton.joints[i];
    if (i > 0) out.put(',');
    out.put("{\"channels\":[");
    for (std::size_t c = 0; c < j.channels.size(); ++c) {
      if (c > 0) out.put(',');
      out.put('"');
      out.put(motion::channel_name(j.channels[c]));
      out.put('"');
    }
    out.put(']');
    if (j.end_site) {
      out.put(",\"end_site\":");
      out.json_vector(*j.end_site);
    }
    out.put(",\"name\":");
    out.json_string(j.name);
    out.put(",\"offset\":");
    out.json_vector(j.offset);
    out.put(",\"parent\":");
    out.integer(j.parent);
    out.put('}');
  }
  out.put("]}}\n");
}

}  // namespace

ExportFormatter::ExportFormatter(ExportFormat format, const motion::Skeleton& skeleton,
                                 std::int64_t first_frame, std::int64_t frame_count)
    : format_(format),
      skeleton_(skeleton),
      channels_(skeleton),
      first_frame_(first_frame),
      frame_count_(frame_count) {}

void ExportFormatter::append_head(std::string& out, double frame_time_s) const {
  switch (format_) {
    case ExportFormat::kBvh:
      io::append_bvh_head(out, skeleton_, static_cast<std::size_t>(frame_count_), frame_time_s);
      break;
    case ExportFormat::kCsv: {
      TextOut text(append_to(out));
      csv_head(text, skeleton_);
      break;
    }
    case ExportFormat::kJson: {
      TextOut text(append_to(out));
      json_head(text, frame_time_s, first_frame_, frame_count_);
      break;
    }
    case ExportFormat::kNpy:
      out += npy_channels_head(skeleton_, static_cast<std::size_t>(frame_count_));
      break;
  }
}

void ExportFormatter::append_frames(std::string& out, const motion::Clip& clip,
                                    std::int64_t clip_first, std::size_t begin, std::size_t end,
                                    std::span<const double> rows) const {
  switch (format_) {
    case ExportFormat::kBvh:
      io::append_bvh_frames(out, channels_, clip, begin, end, rows);
      break;
    case ExportFormat::kCsv: {
      TextOut text(append_to(out));
      csv_frames(text, channels_, clip, clip_first, begin, end, rows);
      break;
    }
    case ExportFormat::kJson: {
      TextOut text(append_to(out));
      json_frames(text, channels_, clip, clip_first, first_frame_, begin, end, rows);
      break;
    }
    case ExportFormat::kNpy:
      append_npy_channel_frames(out, channels_, clip, begin, end, rows);
      break;
  }
}

void ExportFormatter::append_tail(std::string& out) const {
  if (format_ == ExportFormat::kJson) {
    TextOut text(append_to(out));
    json_tail(text, skeleton_);
  }
}

void write_export(std::ostream& out, ExportFormat format, const motion::Skeleton& skeleton,
                  const motion::Clip& clip, std::int64_t first_frame,
                  std::span<const double> rows) {
  if (format == ExportFormat::kBvh) return io::write_bvh(out, skeleton, clip, rows);
  if (format == ExportFormat::kNpy) return write_npy_channels(out, skeleton, clip, rows);
  // CSV and JSON go through one TextOut straight to the stream, as a server's answer does.
  const motion::PoseChannels channels(skeleton);
  TextOut text(write_to(out));
  if (format == ExportFormat::kCsv) {
    csv_head(text, skeleton);
    csv_frames(text, channels, clip, first_frame, 0, clip.frame_count, rows);
  } else {
    json_head(text, clip.frame_time_s, first_frame, static_cast<std::int64_t>(clip.frame_count));
    json_frames(text, channels, clip, first_frame, first_frame, 0, clip.frame_count, rows);
    json_tail(text, skeleton);
  }
}

}  // namespace mocarc::service
