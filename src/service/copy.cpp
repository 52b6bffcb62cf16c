#include "service/copy.h"

#include <limits>
#include <map>

namespace mocarc::service {

namespace {

Result<store::NewClip> clip_to_copy(
    store::Archive& source, const store::ClipRecord& record,
    const std::map<std::int64_t, store::StoredSearchFeatures>& features) {
  auto payload = source.load_clip(record.id, 0, std::numeric_limits<std::int64_t>::max());
  if (!payload) return payload.error();
  auto segments = source.clip_segments(record.id);
  if (!segments) return segments.error();
  store::NewClip clip;
  clip.record = payload->record;
  clip.skeleton = std::move(payload->skeleton);
  clip.header = std::move(payload->header);
  clip.euler_anchor_bytes = payload->euler_anchor_bytes;
  std::map<std::int64_t, int> model_index;
  for (store::StoredModel& m : payload->models) {
    model_index[m.id] = static_cast<int>(clip.models.size());
    clip.models.push_back({std::move(m.content_hash), std::move(m.topology_hash), m.components,
                           std::move(m.payload)});
  }
  for (const store::SegmentRecord& g : *segments) {
    const int model = g.model_id ? model_index.at(*g.model_id) : -1;
    clip.segments.push_back({g.first_frame, g.frame_count, model, g.variant});
  }
  for (store::StoredBlock& b : payload->blocks) {
    clip.blocks.push_back(
        {std::move(b.stream), b.first_frame, b.frame_count, std::move(b.payload)});
  }
  auto f = features.find(record.id);
  if (f != features.end() && f->second.present) {
    clip.search_features =
        store::NewSearchFeatures{f->second.samples, f->second.features, f->second.problem};
  }
  return clip;
}

}  // namespace

Result<CopySummary> copy_archive(store::Archive& source, store::Archive& destination,
                                 const std::function<void(const std::string&)>& on_clip) {
  auto records = source.list_clips(std::nullopt);
  if (!records) return records.error();
  auto features = source.load_search_features(std::nullopt);
  if (!features) return features.error();
  std::map<std::int64_t, store::StoredSearchFeatures> features_by_clip;
  for (store::StoredSearchFeatures& f : *features) features_by_clip[f.clip_id] = std::move(f);

  CopySummary summary;
  for (const store::ClipRecord& record : *records) {
    const std::string label = record.collection + "/" + record.name;
    auto there = destination.find_clip(record.collection, record.name);
    if (!there) return there.error();
    if (there->has_value()) {
      if ((*there)->source_hash != record.source_hash) {
        return make_error(ErrorCode::kConflict,
                          destination.name() + ": clip '" + label +
                              "' is already there from another source; remove it first");
      }
      summary.already_there += 1;
      continue;
    }
    auto clip = clip_to_copy(source, record, features_by_clip);
    if (!clip) return make_error(clip.error().code, label + ": " + clip.error().message);
    auto id = destination.insert_clip(*clip, false);
    if (!id) return id.error();
    summary.copied += 1;
    summary.frames += record.frames;
    if (on_clip) on_clip(label);
  }
  return summary;
}

}  // namespace mocarc::service
