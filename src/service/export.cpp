#include "service/export.h"

#include <charconv>
#include <nlohmann/json.hpp>

#include "io/bvh_writer.h"
#include "motion/kinematics.h"
#include "motion/pose_channels.h"

namespace mocarc::service {

Result<ExportFormat> parse_export_format(std::string_view name) {
  if (name == "bvh") return ExportFormat::kBvh;
  if (name == "csv") return ExportFormat::kCsv;
  if (name == "json") return ExportFormat::kJson;
  return make_error(ErrorCode::kUsage,
                    "unknown format '" + std::string(name) + "' (use bvh, csv or json)");
}

namespace {

// Shortest text that reads back to the same double.
void put_number(std::ostream& out, double v) {
  char text[32];
  const auto [end, ec] = std::to_chars(text, text + sizeof text, v);
  out.write(text, end - text);
}

void write_csv(std::ostream& out, const motion::Skeleton& skeleton, const motion::Clip& clip,
               std::int64_t first_frame) {
  out << "frame";
  for (const motion::Joint& j : skeleton.joints) {
    for (motion::ChannelType c : j.channels) out << ',' << j.name << '.' << motion::channel_name(c);
  }
  out << '\n';
  const motion::PoseChannels channels(skeleton);
  const std::vector<double> rows = channels.all_rows(clip);
  const int n = channels.channel_count();
  for (std::size_t f = 0; f < clip.frame_count; ++f) {
    out << first_frame + static_cast<std::int64_t>(f);
    for (int c = 0; c < n; ++c) {
      out << ',';
      put_number(out, rows[f * n + c]);
    }
    out << '\n';
  }
}

void write_json(std::ostream& out, const motion::Skeleton& skeleton, const motion::Clip& clip,
                std::int64_t first_frame) {
  using nlohmann::json;
  json joints = json::array();
  for (const motion::Joint& j : skeleton.joints) {
    json channels = json::array();
    for (motion::ChannelType c : j.channels) channels.push_back(motion::channel_name(c));
    json joint = {{"name", j.name},
                  {"parent", j.parent},
                  {"offset", {j.offset.x(), j.offset.y(), j.offset.z()}},
                  {"channels", channels}};
    if (j.end_site) joint["end_site"] = {j.end_site->x(), j.end_site->y(), j.end_site->z()};
    joints.push_back(std::move(joint));
  }
  const motion::PoseChannels channels(skeleton);
  const std::vector<double> rows = channels.all_rows(clip);
  const motion::ForwardKinematics fk(skeleton);
  std::vector<Eigen::Vector3d> points(fk.point_count());
  json frames = json::array();
  const int n = channels.channel_count();
  for (std::size_t f = 0; f < clip.frame_count; ++f) {
    fk.positions(clip, f, points.data());
    json positions = json::array();
    for (const Eigen::Vector3d& p : points) positions.push_back({p.x(), p.y(), p.z()});
    frames.push_back(
        {{"index", first_frame + static_cast<std::int64_t>(f)},
         {"channels", std::vector<double>(rows.begin() + f * n, rows.begin() + (f + 1) * n)},
         {"positions", std::move(positions)}});
  }
  const json doc = {{"skeleton", {{"joints", joints}}},
                    {"frame_time_s", clip.frame_time_s},
                    {"first_frame", first_frame},
                    {"frame_count", clip.frame_count},
                    {"points", "joints in order, then End Sites in joint order"},
                    {"frames", frames}};
  out << doc.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
}

}  // namespace

void write_export(std::ostream& out, ExportFormat format, const motion::Skeleton& skeleton,
                  const motion::Clip& clip, std::int64_t first_frame) {
  switch (format) {
    case ExportFormat::kBvh:
      io::write_bvh(out, skeleton, clip);
      break;
    case ExportFormat::kCsv:
      write_csv(out, skeleton, clip, first_frame);
      break;
    case ExportFormat::kJson:
      write_json(out, skeleton, clip, first_frame);
      break;
  }
}

}  // namespace mocarc::service
