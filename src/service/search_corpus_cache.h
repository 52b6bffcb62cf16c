// The search corpus of one archive, kept between searches (a server's): loading it decodes
// every clip's features, which is most of a search's time on a large archive. It is loaded
// again when the archive's clips change (store::ClipSetVersion, read on every get) or when it
// is older than `max_age_s`: `mocarc reindex` rewrites features without changing the clips.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>

#include "service/search.h"

namespace mocarc::service {

class SearchCorpusCache {
 public:
  explicit SearchCorpusCache(double max_age_s = 60.0) : max_age_s_(max_age_s) {}

  // The corpus, loaded through `archive` when the one held is out of date. Searches that come
  // while it loads wait for it rather than load it again.
  Result<std::shared_ptr<const SearchCorpus>> get(store::Archive& archive);
  std::int64_t loads() const;

 private:
  const double max_age_s_;
  mutable std::mutex mutex_;
  std::shared_ptr<const SearchCorpus> corpus_;
  std::chrono::steady_clock::time_point loaded_at_;
  std::int64_t loads_ = 0;
};

}  // namespace mocarc::service
