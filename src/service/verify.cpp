#include "service/verify.h"

#include <map>

#include "service/clip_codec.h"
#include "service/search.h"

namespace mocarc::service {

Result<VerifySummary> verify_archive(store::Archive& archive) {
  VerifySummary summary;
  auto problems = archive.verify_storage();
  if (!problems) return problems.error();
  summary.problems = std::move(*problems);
  auto clips = archive.list_clips(std::nullopt);
  if (!clips) return clips.error();
  auto features = archive.load_search_features(std::nullopt);
  if (!features) return features.error();
  std::map<std::int64_t, store::StoredSearchFeatures> features_of;
  for (store::StoredSearchFeatures& f : *features) features_of[f.clip_id] = std::move(f);
  for (const store::ClipRecord& record : *clips) {
    ++summary.clips;
    const std::string where =
        "clip " + std::to_string(record.id) + " (" + record.collection + "/" + record.name + ")";
    auto payload = archive.load_clip(record.id, 0, record.frames);
    if (!payload) {
      summary.problems.push_back({where, payload.error().message});
      continue;
    }
    auto clip = decode_range(*payload, 0, record.frames);
    if (!clip) {
      summary.problems.push_back({where, clip.error().message});
      continue;
    }
    if (static_cast<std::int64_t>(clip->frame_count) != record.frames) {
      summary.problems.push_back({where, "decoded " + std::to_string(clip->frame_count) +
                                             " frames, expected " + std::to_string(record.frames)});
      continue;
    }
    summary.frames_decoded += record.frames;
    if (auto problem = check_search_features(features_of[record.id], payload->skeleton, *clip)) {
      summary.problems.push_back({where + " search features", *problem});
    }
  }
  return summary;
}

}  // namespace mocarc::service
