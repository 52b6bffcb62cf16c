#include "service/search.h"

#include <algorithm>
#include <chrono>
#include <nlohmann/json.hpp>

#include "io/bvh_reader.h"
#include "io/file_text.h"
#include "search/motion_index.h"
#include "search/pose_features.h"
#include "service/clip_codec.h"

namespace mocarc::service {

namespace {

std::string label(const std::string& collection, const std::string& name) {
  return collection + "/" + name;
}

// The query's samples: [first, first + count) of `features`.
struct QuerySpan {
  std::int32_t first = 0;
  std::int32_t count = 0;
};

QuerySpan span_of(std::int32_t samples, std::int64_t frames, double frame_time_s,
                  const std::optional<FrameRange>& range) {
  if (!range) return {0, samples};
  std::int32_t first = search::sample_at_frame(range->first, frame_time_s);
  std::int32_t end = search::sample_at_frame(range->first + range->count, frame_time_s);
  if (range->first + range->count >= frames) end = samples;
  first = std::min(first, samples - 1);
  end = std::clamp(end, first + 1, samples);  // at least one sample
  return {first, end - first};
}

std::int64_t frame_at(std::int32_t sample, std::int32_t samples, std::int64_t frames,
                      double frame_time_s) {
  if (sample >= samples) return frames;
  return std::min(frames, search::frame_of_sample(sample, frame_time_s));
}

}  // namespace

store::NewSearchFeatures search_features_for(const motion::Skeleton& skeleton,
                                             const motion::Clip& decoded,
                                             const search::RoleOverrides& overrides) {
  store::NewSearchFeatures out;
  auto roles = search::find_roles(skeleton, overrides);
  if (!roles) {
    out.problem = roles.error().message;
    return out;
  }
  auto features = search::compute_features(skeleton, decoded, *roles);
  if (!features) {
    out.problem = features.error().message;
    return out;
  }
  out.samples = features->samples;
  out.features = search::encode_features(*features);
  return out;
}

std::optional<std::string> check_search_features(const store::StoredSearchFeatures& stored,
                                                 const motion::Skeleton& skeleton,
                                                 const motion::Clip& decoded) {
  if (!stored.present) return "missing (run mocarc reindex)";
  if (stored.features.empty()) {
    if (stored.problem.empty()) return "neither features nor the reason why there are none";
    return std::nullopt;  // a skeleton without roles: the reason is what is stored
  }
  auto features = search::decode_features(stored.features, "stored");
  if (!features) return features.error().message;
  if (features->samples != stored.samples) {
    return "the row says " + std::to_string(stored.samples) + " samples, the blob holds " +
           std::to_string(features->samples);
  }
  for (int joint : features->roles.joint) {
    if (joint < 0 || joint >= skeleton.joint_count())
      return "a role names joint " + std::to_string(joint) + ", which the skeleton does not have";
  }
  auto again = search::compute_features(skeleton, decoded, features->roles);
  if (!again) return again.error().message;
  if (again->samples != features->samples || again->values != features->values) {
    return "they differ from the features of the clip's frames (run mocarc reindex)";
  }
  return std::nullopt;
}

Result<search::RoleOverrides> load_role_overrides(const std::string& path) {
  auto text = io::read_file_text(path);
  if (!text) return text.error();
  return search::parse_role_overrides(*text, path);
}

Result<ReindexSummary> reindex_archive(store::Archive& archive,
                                       const std::optional<std::string>& collection,
                                       const search::RoleOverrides& overrides) {
  auto clips = archive.list_clips(collection);
  if (!clips) return clips.error();
  ReindexSummary summary;
  for (const store::ClipRecord& record : *clips) {
    ++summary.clips;
    const std::string where =
        "clip " + std::to_string(record.id) + " (" + label(record.collection, record.name) + ")";
    auto payload = archive.load_clip(record.id, 0, record.frames);
    if (!payload) {
      ++summary.failed;
      summary.problems.push_back(where + ": " + payload.error().message);
      continue;
    }
    auto decoded = decode_range(*payload, 0, record.frames);
    if (!decoded) {
      ++summary.failed;
      summary.problems.push_back(where + ": " + decoded.error().message);
      continue;
    }
    const store::NewSearchFeatures features =
        search_features_for(payload->skeleton, *decoded, overrides);
    if (Status st = archive.put_search_features(record.id, features); !st) return st.error();
    if (features.problem.empty()) {
      ++summary.indexed;
    } else {
      ++summary.without_roles;
    }
  }
  return summary;
}

Status SearchRequest::validate() const {
  if (like.empty() == like_file.empty()) {
    return make_error(ErrorCode::kUsage, "give one query: --like CLIP or --like-file FILE");
  }
  if (top < 1) {
    return make_error(ErrorCode::kUsage,
                      "--top must be at least 1 (it is " + std::to_string(top) + ")");
  }
  if (top > 10000) return make_error(ErrorCode::kUsage, "--top must be at most 10000");
  if (same_skeleton && !like_file.empty()) {
    return make_error(ErrorCode::kUsage,
                      "--same-skeleton needs a query clip of the archive (--like)");
  }
  return Status::success();
}

Result<std::shared_ptr<const SearchCorpus>> load_search_corpus(store::Archive& archive) {
  auto corpus = std::make_shared<SearchCorpus>();
  auto version = archive.clip_set_version();
  if (!version) return version.error();
  corpus->version = *version;
  auto rows = archive.load_search_features(std::nullopt);
  if (!rows) return rows.error();
  for (store::StoredSearchFeatures& row : *rows) {
    std::string reason;
    if (!row.present) {
      reason = "no search features (run mocarc reindex)";
    } else if (!row.problem.empty()) {
      reason = row.problem;
    }
    if (!reason.empty()) {
      corpus->excluded.push_back(
          {{row.clip_id, std::move(row.collection), std::move(row.name), std::move(reason)},
           row.present});
      continue;
    }
    auto features = search::decode_features(
        row.features, "clip " + std::to_string(row.clip_id) + " search features");
    if (!features) return features.error();
    corpus->by_clip_id[row.clip_id] = corpus->index.clips().size();
    search::IndexedClip clip;
    clip.clip_id = row.clip_id;
    clip.skeleton_id = row.skeleton_id;
    clip.collection = std::move(row.collection);
    clip.name = std::move(row.name);
    clip.frame_time_s = row.frame_time_s;
    clip.frames = row.frames;
    corpus->index.add(std::move(clip), *features);
  }
  return std::shared_ptr<const SearchCorpus>(std::move(corpus));
}

Result<SearchResult> search_corpus(const SearchCorpus& corpus, store::Archive& archive,
                                   const SearchRequest& request) {
  const auto start = std::chrono::steady_clock::now();
  MOCARC_RETURN_IF_ERROR(request.validate());
  const search::MotionIndex& index = corpus.index;
  SearchResult result;
  std::optional<search::FeatureSequence> file_features;  // a query from outside the archive
  std::optional<std::size_t> query_clip;                 // or one of the index's clips
  std::int32_t query_samples = 0;
  std::int64_t query_frames = 0;
  double query_frame_time_s = 0.0;
  search::MatchFilter filter;
  if (request.collection) filter.only_collection = *request.collection;
  if (!request.like.empty()) {
    auto record = archive.resolve_clip(request.like);
    if (!record) return record.error();
    result.query = label(record->collection, record->name);
    result.query_clip_id = record->id;
    query_frames = record->frames;
    query_frame_time_s = record->frame_time_s;
    if (!request.include_self) filter.exclude_clip = record->id;
    if (request.same_skeleton) filter.only_skeleton = record->skeleton_id;
    auto found = corpus.by_clip_id.find(record->id);
    if (found == corpus.by_clip_id.end()) {
      for (const SearchCorpus::Excluded& e : corpus.excluded) {
        if (e.clip.clip_id != record->id) continue;
        return make_error(e.has_row ? ErrorCode::kUsage : ErrorCode::kNotFound,
                          result.query + ": " + e.clip.reason);
      }
      // Archived after the corpus was read: the next search reads it anew.
      return make_error(ErrorCode::kNotFound,
                        result.query + ": not in the search index yet; search again");
    }
    query_clip = found->second;
    query_samples = index.clips()[found->second].samples;
  } else {
    auto file = io::read_bvh_file(request.like_file);
    if (!file) return file.error();
    auto roles = search::find_roles(file->skeleton, request.roles);
    if (!roles) {
      return make_error(ErrorCode::kUsage, request.like_file + ": " + roles.error().message);
    }
    auto features = search::compute_features(file->skeleton, file->clip, *roles);
    if (!features) {
      return make_error(ErrorCode::kUsage, request.like_file + ": " + features.error().message);
    }
    query_samples = features->samples;
    file_features = std::move(*features);
    result.query = request.like_file;
    query_frames = static_cast<std::int64_t>(file->clip.frame_count);
    query_frame_time_s = file->clip.frame_time_s;
  }
  std::optional<FrameRange> range;
  if (request.frames) {
    auto parsed = parse_frame_range(*request.frames, query_frames);
    if (!parsed) {
      return make_error(parsed.error().code, result.query + ": " + parsed.error().message);
    }
    if (parsed->count == 0) {
      return make_error(ErrorCode::kUsage,
                        result.query + ": --frames '" + *request.frames + "' holds no frames");
    }
    range = *parsed;
  }
  auto in_collection = [&](const std::string& collection) {
    return !request.collection || collection == *request.collection;
  };
  for (const SearchCorpus::Excluded& e : corpus.excluded) {
    if (in_collection(e.clip.collection)) result.left_out.push_back(e.clip);
  }
  if (request.collection && result.left_out.empty() &&
      std::none_of(index.clips().begin(), index.clips().end(),
                   [&](const search::IndexedClip& c) { return in_collection(c.collection); })) {
    return make_error(ErrorCode::kNotFound, "no clips in collection '" + *request.collection + "'");
  }

  const QuerySpan span = span_of(query_samples, query_frames, query_frame_time_s, range);
  result.whole_clip = !range;
  result.first_frame = range ? range->first : 0;
  result.end_frame = range ? range->first + range->count : query_frames;
  const search::QuerySequence query =
      query_clip ? index.query_of(*query_clip, span.first, span.count)
                 : search::make_query(*file_features, span.first, span.count);
  const auto top = static_cast<std::size_t>(request.top);
  const std::vector<search::Match> matches =
      range ? index.match_ranges(query, top, filter) : index.match_clips(query, top, filter);
  for (const search::Match& m : matches) {
    const search::IndexedClip& c = index.clips()[m.clip];
    SearchHit hit;
    hit.rank = static_cast<int>(result.hits.size()) + 1;
    hit.clip_id = c.clip_id;
    hit.collection = c.collection;
    hit.name = c.name;
    hit.first_frame = frame_at(m.first_sample, c.samples, c.frames, c.frame_time_s);
    hit.end_frame =
        std::max(hit.first_frame + 1, frame_at(m.end_sample, c.samples, c.frames, c.frame_time_s));
    hit.distance = m.distance;
    result.hits.push_back(std::move(hit));
  }
  for (const search::IndexedClip& c : index.clips()) {
    if (!index.admits(c, filter)) continue;
    ++result.clips_searched;
    result.samples_searched += c.samples;
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

Result<SearchResult> search_archive(store::Archive& archive, const SearchRequest& request) {
  const auto start = std::chrono::steady_clock::now();
  MOCARC_RETURN_IF_ERROR(request.validate());
  auto corpus = load_search_corpus(archive);
  if (!corpus) return corpus.error();
  auto result = search_corpus(**corpus, archive, request);
  if (result) {
    result->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return result;
}

nlohmann::json search_json(const SearchResult& r) {
  nlohmann::json query = {{"name", r.query},
                          {"from", r.first_frame},
                          {"to", r.end_frame},
                          {"whole_clip", r.whole_clip}};
  if (r.query_clip_id) query["id"] = *r.query_clip_id;
  nlohmann::json matches = nlohmann::json::array();
  for (const SearchHit& h : r.hits) {
    matches.push_back({{"rank", h.rank},
                       {"id", h.clip_id},
                       {"collection", h.collection},
                       {"name", h.name},
                       {"from", h.first_frame},
                       {"to", h.end_frame},
                       {"distance", h.distance}});
  }
  nlohmann::json left_out = nlohmann::json::array();
  for (const LeftOutClip& c : r.left_out) {
    left_out.push_back(
        {{"id", c.clip_id}, {"collection", c.collection}, {"name", c.name}, {"reason", c.reason}});
  }
  return {{"query", std::move(query)},
          {"matches", std::move(matches)},
          {"left_out", std::move(left_out)},
          {"searched", {{"clips", r.clips_searched}, {"samples", r.samples_searched}}},
          {"seconds", r.seconds}};
}

}  // namespace mocarc::service
