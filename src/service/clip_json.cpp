#include "service/clip_json.h"

#include <cstdio>
#include <nlohmann/json.hpp>

#include "service/units.h"

namespace mocarc::service {

namespace {

double fps_of(const store::ClipRecord& c) {
  return c.frame_time_s > 0 ? 1.0 / c.frame_time_s : 0.0;
}

}  // namespace

nlohmann::json clip_json(const store::ClipRecord& c) {
  return {{"id", c.id},
          {"name", c.name},
          {"collection", c.collection},
          {"frames", c.frames},
          {"fps", fps_of(c)},
          {"frame_time_s", c.frame_time_s},
          {"joints", c.joints},
          {"channels", c.channels},
          {"raw_f32_bytes", c.raw_f32_bytes},
          {"stored_bytes", c.stored_bytes},
          {"codec", c.codec},
          {"codec_variant", c.codec_variant},
          {"units", c.units},
          {"units_detected", c.units_detected},
          {"error_target_kind", c.error_target_kind},
          {"error_target", c.error_target},
          {"tolerance_cap", c.tolerance_cap},
          {"error_metric", metric_label(c)},
          {"shell_distance", c.shell_distance},
          {"metric_max_err", c.metric_max_err},
          {"max_err", c.max_err},
          {"mean_err", c.mean_err},
          {"d", c.distortion},
          {"source_path", c.source_path}};
}

std::string metric_label(const store::ClipRecord& c) {
  if (c.error_target_kind != "tolerance" && !(c.tolerance_cap > 0.0)) return "";
  if (!(c.shell_distance > 0.0)) return "joints";
  char text[64];
  if (const auto cm = centimetres_per_unit(c.units)) {
    std::snprintf(text, sizeof text, "shell %.4gcm", c.shell_distance * *cm);
  } else {
    std::snprintf(text, sizeof text, "shell %.4g", c.shell_distance);
  }
  return text;
}

nlohmann::json clip_detail_json(const store::ClipRecord& c,
                                const std::vector<store::SegmentRecord>& segments) {
  nlohmann::json detail = clip_json(c);
  const double duration_s = static_cast<double>(c.frames) * c.frame_time_s;
  detail["skeleton_id"] = c.skeleton_id;
  detail["source_format"] = c.source_format;
  detail["source_hash"] = c.source_hash;
  detail["source_bytes"] = c.source_bytes;
  detail["duration_s"] = duration_s;
  detail["ratio"] =
      c.stored_bytes > 0 ? static_cast<double>(c.raw_f32_bytes) / c.stored_bytes : 0.0;
  detail["bytes_per_second"] = duration_s > 0 ? c.stored_bytes / duration_s : 0.0;
  detail["ingested_at"] = c.ingested_at;
  nlohmann::json list = nlohmann::json::array();
  for (const store::SegmentRecord& g : segments) {
    nlohmann::json segment = {
        {"first_frame", g.first_frame}, {"frame_count", g.frame_count}, {"variant", g.variant}};
    if (g.model_id) {
      segment["model"] = {{"id", *g.model_id},
                          {"content_hash", g.model_hash},
                          {"components", g.model_components},
                          {"bytes", g.model_bytes},
                          {"clips", g.model_clips}};
    } else {
      segment["model"] = nullptr;
    }
    list.push_back(std::move(segment));
  }
  detail["segments"] = std::move(list);
  return detail;
}

}  // namespace mocarc::service
