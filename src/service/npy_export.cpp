#include "service/npy_export.h"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>

#include "motion/kinematics.h"
#include "motion/pose_channels.h"

namespace mocarc::service {

namespace {

static_assert(std::endian::native == std::endian::little, "npy is written as '<f4'");

// The header: magic, version 1.0, its length, then a Python dict literal padded with spaces to
// a multiple of 64 bytes and ended by '\n', so that the data are aligned.
std::string npy_header(const std::string& shape) {
  std::string dict = "{'descr': '<f4', 'fortran_order': False, 'shape': " + shape + ", }";
  const std::size_t preamble = 10;  // magic (6), version (2), header length (2)
  const std::size_t total = (preamble + dict.size() + 1 + 63) / 64 * 64;
  dict.append(total - preamble - dict.size() - 1, ' ');
  dict += '\n';
  std::string out = "\x93NUMPY";
  out += '\x01';
  out += '\x00';
  out += static_cast<char>(dict.size() & 0xff);
  out += static_cast<char>(dict.size() >> 8);
  return out + dict;
}

std::string shape_2d(std::size_t a, std::size_t b) {
  return "(" + std::to_string(a) + ", " + std::to_string(b) + ")";
}
std::string shape_3d(std::size_t a, std::size_t b) {
  return "(" + std::to_string(a) + ", " + std::to_string(b) + ", 3)";
}

std::size_t end_sites(const motion::Skeleton& skeleton) {
  std::size_t n = 0;
  for (const motion::Joint& j : skeleton.joints) n += j.end_site.has_value();
  return n;
}

// Values written a buffer at a time.
class FloatOut {
 public:
  explicit FloatOut(std::ostream& out) : out_(out) { buffer_.reserve(kBufferFloats); }
  ~FloatOut() { flush(); }
  void put(double v) {
    buffer_.push_back(static_cast<float>(v));
    if (buffer_.size() == kBufferFloats) flush();
  }
  void flush() {
    out_.write(reinterpret_cast<const char*>(buffer_.data()),
               static_cast<std::streamsize>(buffer_.size() * sizeof(float)));
    buffer_.clear();
  }

 private:
  static constexpr std::size_t kBufferFloats = 16 * 1024;
  std::ostream& out_;
  std::vector<float> buffer_;
};

}  // namespace

std::size_t npy_channels_bytes(const motion::Skeleton& skeleton, std::size_t frames) {
  const auto channels = static_cast<std::size_t>(skeleton.channel_count());
  return npy_header(shape_2d(frames, channels)).size() + 4 * frames * channels;
}

std::size_t npy_positions_bytes(const motion::Skeleton& skeleton, std::size_t frames) {
  const std::size_t points = skeleton.joints.size() + end_sites(skeleton);
  return npy_header(shape_3d(frames, points)).size() + 12 * frames * points;
}

std::string npy_channels_head(const motion::Skeleton& skeleton, std::size_t frames) {
  return npy_header(shape_2d(frames, static_cast<std::size_t>(skeleton.channel_count())));
}

void append_npy_channel_frames(std::string& out, const motion::PoseChannels& channels,
                               const motion::Clip& clip, std::size_t begin, std::size_t end,
                               std::span<const double> rows) {
  const auto n = static_cast<std::size_t>(channels.channel_count());
  motion::ChannelRows source(channels, clip, rows);
  const std::size_t at = out.size();
  out.resize(at + (end - begin) * n * sizeof(float));
  char* next = out.data() + at;
  for (std::size_t f = begin; f < end; ++f) {
    const double* row = source.row(f);
    for (std::size_t c = 0; c < n; ++c) {
      const auto value = static_cast<float>(row[c]);
      std::memcpy(next, &value, sizeof value);
      next += sizeof value;
    }
  }
}

void write_npy_channels(std::ostream& out, const motion::Skeleton& skeleton,
                        const motion::Clip& clip, std::span<const double> rows) {
  // In pieces, so that a long range's values are never all held twice.
  constexpr std::size_t kFramesPerWrite = 1024;
  const motion::PoseChannels channels(skeleton);
  std::string bytes = npy_channels_head(skeleton, clip.frame_count);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  for (std::size_t f = 0; f < clip.frame_count; f += kFramesPerWrite) {
    bytes.clear();
    append_npy_channel_frames(bytes, channels, clip, f,
                              std::min(clip.frame_count, f + kFramesPerWrite), rows);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
}

void write_npy_positions(std::ostream& out, const motion::Skeleton& skeleton,
                         const motion::Clip& clip) {
  const motion::ForwardKinematics fk(skeleton);
  const auto points = static_cast<std::size_t>(fk.point_count());
  out << npy_header(shape_3d(clip.frame_count, points));
  std::vector<Eigen::Vector3d> frame(points);
  FloatOut floats(out);
  for (std::size_t f = 0; f < clip.frame_count; ++f) {
    fk.positions(clip, f, frame.data());
    for (const Eigen::Vector3d& p : frame) {
      floats.put(p.x());
      floats.put(p.y());
      floats.put(p.z());
    }
  }
}

std::vector<std::string> channel_names(const motion::Skeleton& skeleton) {
  std::vector<std::string> names;
  for (const motion::Joint& j : skeleton.joints) {
    for (motion::ChannelType c : j.channels) {
      names.push_back(j.name + "." + std::string(motion::channel_name(c)));
    }
  }
  return names;
}

std::vector<std::string> point_names(const motion::Skeleton& skeleton) {
  std::vector<std::string> names;
  for (const motion::Joint& j : skeleton.joints) names.push_back(j.name);
  for (const motion::Joint& j : skeleton.joints) {
    if (j.end_site) names.push_back(j.name + ".end_site");
  }
  return names;
}

}  // namespace mocarc::service
