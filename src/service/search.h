// Search by example: "clips and ranges that move like this one" over the archive's stored
// features (search/motion_index.h), and the features ingest and `mocarc reindex` store.
#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "motion/clip.h"
#include "search/body_roles.h"
#include "search/motion_index.h"
#include "store/archive.h"

namespace mocarc::service {

// The features of a decoded clip as the archive keeps them: from the archive's own frames, so
// that ingest and reindex store the same bytes. A skeleton without roles gets a row that says so.
store::NewSearchFeatures search_features_for(const motion::Skeleton& skeleton,
                                             const motion::Clip& decoded,
                                             const search::RoleOverrides& overrides = {});

// What is wrong with a clip's stored features, if anything: missing, unreadable, or not what
// its decoded frames give with the roles they name (for `verify`).
std::optional<std::string> check_search_features(const store::StoredSearchFeatures& stored,
                                                 const motion::Skeleton& skeleton,
                                                 const motion::Clip& decoded);

// A role mapping file (search/body_roles.h), read and parsed.
Result<search::RoleOverrides> load_role_overrides(const std::string& path);

struct ReindexSummary {
  std::int64_t clips = 0;
  std::int64_t indexed = 0;  // with features
  std::int64_t without_roles = 0;
  std::int64_t failed = 0;  // could not be decoded; listed in `problems`
  std::vector<std::string> problems;
};
// Decodes every clip (of `collection`, if given) and stores its features anew.
Result<ReindexSummary> reindex_archive(store::Archive& archive,
                                       const std::optional<std::string>& collection,
                                       const search::RoleOverrides& overrides);

struct SearchRequest {
  std::string like;                   // a clip's name or id, or
  std::string like_file;              // a BVH file outside the archive
  std::optional<std::string> frames;  // "A:B" as for extract; none: the whole clip
  std::int64_t top = 10;
  std::optional<std::string> collection;  // search only this collection
  bool same_skeleton = false;             // only clips of the query's skeleton
  bool include_self = false;              // the query clip may match itself
  search::RoleOverrides roles;            // for a like_file's skeleton

  Status validate() const;
};

struct SearchHit {
  int rank = 0;  // 1-based
  std::int64_t clip_id = 0;
  std::string collection;
  std::string name;
  std::int64_t first_frame = 0;
  std::int64_t end_frame = 0;  // exclusive
  double distance = 0.0;
};

struct LeftOutClip {
  std::int64_t clip_id = 0;
  std::string collection;
  std::string name;
  std::string reason;
};

struct SearchResult {
  std::string query;  // the clip's collection/name, or the file
  std::optional<std::int64_t> query_clip_id;
  std::int64_t first_frame = 0, end_frame = 0;
  bool whole_clip = true;
  std::vector<SearchHit> hits;
  std::vector<LeftOutClip> left_out;  // clips the search could not look at, with why
  std::int64_t clips_searched = 0;
  std::int64_t samples_searched = 0;
  double seconds = 0.0;  // loading the features included
};

// Every clip's stored features, decoded and indexed: what a search looks through, whatever its
// collection filter. Loading it is most of a search's time on a large archive, so a server
// keeps one between requests (service/search_corpus_cache.h).
struct SearchCorpus {
  store::ClipSetVersion version;  // of the archive, read before the features
  search::MotionIndex index;      // every clip with features
  std::unordered_map<std::int64_t, std::size_t> by_clip_id;  // into index.clips()
  struct Excluded {
    LeftOutClip clip;
    bool has_row = false;  // false: no features row at all (archived before search)
  };
  std::vector<Excluded> excluded;  // every clip without features, with why
};
Result<std::shared_ptr<const SearchCorpus>> load_search_corpus(store::Archive& archive);

// Errors: kUsage for a bad request (K = 0, a range past the end, a query clip whose skeleton
// has no body roles), kNotFound for an unknown clip or one without features (not reindexed).
// `archive` resolves the query clip; `corpus` should be of the same archive.
Result<SearchResult> search_corpus(const SearchCorpus& corpus, store::Archive& archive,
                                   const SearchRequest& request);
// Loads the corpus, then searches it: for one search.
Result<SearchResult> search_archive(store::Archive& archive, const SearchRequest& request);

// {"query": {...}, "matches": [{rank, id, collection, name, from, to, distance}], "left_out":
// [...], "searched": {clips, samples}, "seconds"}: what `search --json` prints and /search serves.
nlohmann::json search_json(const SearchResult& result);

}  // namespace mocarc::service
