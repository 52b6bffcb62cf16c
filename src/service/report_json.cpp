#include "service/report_json.h"

#include <nlohmann/json.hpp>

#include "service/clip_json.h"

namespace mocarc::service {

namespace {

double ratio_of(std::int64_t raw, std::int64_t stored) {
  return stored > 0 ? static_cast<double>(raw) / static_cast<double>(stored) : 0.0;
}

nlohmann::json distribution_json(const store::Distribution& d) {
  return {{"count", d.count}, {"min", d.min}, {"median", d.median}, {"p90", d.p90}, {"max", d.max}};
}

nlohmann::json model_json(const store::ModelUsage& m) {
  return {{"id", m.model_id}, {"skeleton_id", m.skeleton_id},
          {"kind", m.kind},   {"components", m.components},
          {"bytes", m.bytes}, {"segments", m.segments},
          {"clips", m.clips}};
}

// A clip in the top and worst lists: clip_json plus its ratios and how much of its target it uses.
nlohmann::json ranked_clip_json(const store::ClipRecord& c) {
  nlohmann::json j = clip_json(c);
  j["source_bytes"] = c.source_bytes;
  j["ratio"] = ratio_of(c.raw_f32_bytes, c.stored_bytes);
  j["ratio_vs_source"] = ratio_of(c.source_bytes, c.stored_bytes);
  j["target_use"] = store::target_use(c);
  j["tolerance_use"] = store::tolerance_use(c);
  j["distortion_use"] = store::distortion_use(c);
  return j;
}

nlohmann::json clip_usage_json(const store::ClipDetail& d) {
  nlohmann::json j = clip_detail_json(d.record, {});  // segments: the fuller list below
  j["target_use"] = store::target_use(d.record);
  j["tolerance_use"] = store::tolerance_use(d.record);
  j["distortion_use"] = store::distortion_use(d.record);
  j["header_bytes"] = d.header_bytes;
  j["metadata_bytes"] = d.metadata_bytes;
  j["shared_bytes"] = d.shared_bytes;
  nlohmann::json streams = nlohmann::json::array();
  for (const auto& s : d.streams) {
    streams.push_back({{"stream", s.stream}, {"blocks", s.blocks}, {"bytes", s.bytes}});
  }
  nlohmann::json segments = nlohmann::json::array();
  for (const auto& s : d.segments) {
    segments.push_back({{"id", s.segment_id},
                        {"first_frame", s.first_frame},
                        {"frame_count", s.frame_count},
                        {"model_id", s.model_id ? nlohmann::json(*s.model_id) : nlohmann::json()},
                        {"variant", s.variant},
                        {"blocks", s.blocks},
                        {"block_bytes", s.block_bytes}});
  }
  nlohmann::json models = nlohmann::json::array();
  for (const auto& m : d.models) models.push_back(model_json(m));
  j["streams"] = std::move(streams);
  j["segments"] = std::move(segments);
  j["models"] = std::move(models);
  return j;
}

// The figures added for collection-scale accounting (by skeleton, top and worst clips, model
// sharing, errors, SQLite pages, one clip's detail).
void add_collection_figures(const store::StorageReport& r, nlohmann::json& j) {
  nlohmann::json skeletons = nlohmann::json::array();
  for (const auto& s : r.skeleton_usage) {
    skeletons.push_back({{"skeleton_id", s.skeleton_id},
                         {"joints", s.joints},
                         {"definition_bytes", s.definition_bytes},
                         {"clips", s.clips},
                         {"frames", s.frames},
                         {"raw_f32_bytes", s.raw_f32_bytes},
                         {"stored_bytes", s.stored_bytes},
                         {"ratio", ratio_of(s.raw_f32_bytes, s.stored_bytes)}});
  }
  nlohmann::json top = nlohmann::json::array();
  for (const auto& c : r.top_clips) top.push_back(ranked_clip_json(c));
  nlohmann::json worst = nlohmann::json::array();
  for (const auto& c : r.worst_clips) worst.push_back(ranked_clip_json(c));
  const store::ModelSharing& m = r.model_sharing;
  nlohmann::json most_shared = nlohmann::json::array();
  for (const auto& u : m.most_shared) most_shared.push_back(model_json(u));
  nlohmann::json targets = nlohmann::json::array();
  for (const auto& t : r.errors.targets) {
    targets.push_back({{"kind", t.kind},
                       {"value", t.value},
                       {"tolerance_cap", t.tolerance_cap},
                       {"shell_distance", t.shell_distance},
                       {"clips", t.clips}});
  }
  nlohmann::json btrees = nlohmann::json::array();
  for (const auto& b : r.sqlite.btrees) {
    btrees.push_back({{"name", b.name},
                      {"index", b.index},
                      {"pages", b.pages},
                      {"bytes", b.bytes},
                      {"payload_bytes", b.payload_bytes},
                      {"unused_bytes", b.unused_bytes}});
  }
  j["model_bytes"] = r.model_bytes;
  j["by_skeleton"] = std::move(skeletons);
  j["top_clips"] = std::move(top);
  j["worst_clips"] = std::move(worst);
  j["model_sharing"] = {{"models", m.models},
                        {"model_bytes", m.model_bytes},
                        {"segments", m.segments},
                        {"segments_with_model", m.segments_with_model},
                        {"shared_models", m.shared_models},
                        {"clips_per_model",
                         {{"min", m.clips_per_model_min},
                          {"mean", m.clips_per_model_mean},
                          {"max", m.clips_per_model_max}}},
                        {"bytes_saved_estimate", m.bytes_saved_estimate},
                        {"most_shared", std::move(most_shared)}};
  j["errors"] = {{"targets", std::move(targets)},
                 {"d", distribution_json(r.errors.distortion)},
                 {"max_err", distribution_json(r.errors.max_err)},
                 {"metric_max_err", distribution_json(r.errors.metric_max_err)},
                 {"tolerance_use", distribution_json(r.errors.tolerance_use)},
                 {"distortion_use", distribution_json(r.errors.distortion_use)}};
  j["sqlite"] = {{"page_size", r.sqlite.page_size},
                 {"page_count", r.sqlite.page_count},
                 {"freelist_pages", r.sqlite.freelist_pages},
                 {"other_pages", r.sqlite.other_pages},
                 {"main_file_bytes", r.sqlite.main_file_bytes},
                 {"wal_file_bytes", r.sqlite.wal_file_bytes},
                 {"dbstat", r.sqlite.dbstat},
                 {"btrees", std::move(btrees)}};
  j["by_stream"]["models"] = {{"count", m.models}, {"bytes", r.model_bytes}};
  j["by_stream"]["sqlite"] = {{"bytes", r.sqlite_overhead_bytes}};
  if (r.clip) j["clip"] = clip_usage_json(*r.clip);
}

}  // namespace

nlohmann::json storage_report_json(const store::StorageReport& r) {
  nlohmann::json streams = nlohmann::json::object();
  for (const auto& s : r.streams) streams[s.stream] = {{"blocks", s.blocks}, {"bytes", s.bytes}};
  streams["headers"] = {{"bytes", r.header_bytes}};
  streams["skeletons"] = {{"count", r.skeletons}, {"bytes", r.skeleton_bytes}};
  streams["metadata"] = {{"bytes", r.metadata_bytes}};
  nlohmann::json collections = nlohmann::json::array();
  for (const auto& c : r.collections) {
    collections.push_back({{"collection", c.collection},
                           {"clips", c.clips},
                           {"frames", c.frames},
                           {"raw_f32_bytes", c.raw_f32_bytes},
                           {"stored_bytes", c.stored_bytes},
                           {"source_bytes", c.source_bytes},
                           {"ratio", ratio_of(c.raw_f32_bytes, c.stored_bytes)}});
  }
  nlohmann::json variants = nlohmann::json::array();
  for (const auto& v : r.variants) {
    variants.push_back({{"variant", v.variant},
                        {"clips", v.clips},
                        {"frames", v.frames},
                        {"raw_f32_bytes", v.raw_f32_bytes},
                        {"stored_bytes", v.stored_bytes},
                        {"ratio", ratio_of(v.raw_f32_bytes, v.stored_bytes)}});
  }
  const double bytes_per_second = r.duration_s > 0 ? r.stored_bytes / r.duration_s : 0.0;
  nlohmann::json j = {{"clips", r.clips},
                      {"frames", r.frames},
                      {"duration_s", r.duration_s},
                      {"raw_f32_bytes", r.raw_f32_bytes},
                      {"source_bytes", r.source_bytes},
                      {"stored_bytes", r.stored_bytes},
                      {"db_file_bytes", r.db_file_bytes},
                      {"sqlite_overhead_bytes", r.sqlite_overhead_bytes},
                      {"ratio", ratio_of(r.raw_f32_bytes, r.stored_bytes)},
                      // What users pay for: the archive's file (or database) against raw_f32.
                      {"file_ratio", ratio_of(r.raw_f32_bytes, r.db_file_bytes)},
                      {"index_bytes", r.index_bytes},
                      {"ratio_vs_source", ratio_of(r.source_bytes, r.stored_bytes)},
                      {"bytes_per_second", bytes_per_second},
                      {"by_stream", streams},
                      {"by_collection", collections},
                      {"by_codec_variant", variants}};
  add_collection_figures(r, j);
  return j;
}

}  // namespace mocarc::service
