// Rows of the search_features table (schema/sqlite/001_archive.sql): per clip, the features
// of search by example as the search module stores them (an opaque framed blob here), or why
// the clip has none. Written with the clip (NewClip::search_features) or by `mocarc reindex`
// (Archive::put_search_features), read by Archive::load_search_features; the functions are in
// search_features.cpp.
#pragma once

#include <cstdint>
#include <string>

#include "core/bytes.h"

namespace mocarc::store {

struct NewSearchFeatures {
  std::int64_t samples = 0;
  Bytes features;       // a framed blob; empty when `problem` says why there are none
  std::string problem;  // "" when the clip has features
};

struct StoredSearchFeatures {
  std::int64_t clip_id = 0;
  std::int64_t skeleton_id = 0;
  std::string collection;
  std::string name;
  std::int64_t frames = 0;
  double frame_time_s = 0.0;
  bool present = false;  // false: the clip has no row (archived before search, or not reindexed)
  std::int64_t samples = 0;
  std::string problem;
  Bytes features;
};

}  // namespace mocarc::store
