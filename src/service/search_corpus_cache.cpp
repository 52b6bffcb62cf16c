#include "service/search_corpus_cache.h"

namespace mocarc::service {

Result<std::shared_ptr<const SearchCorpus>> SearchCorpusCache::get(store::Archive& archive) {
  auto version = archive.clip_set_version();
  if (!version) return version.error();
  std::lock_guard lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  if (corpus_ && corpus_->version == *version &&
      std::chrono::duration<double>(now - loaded_at_).count() < max_age_s_) {
    return corpus_;
  }
  auto loaded = load_search_corpus(archive);
  if (!loaded) return loaded.error();
  corpus_ = std::move(*loaded);
  loaded_at_ = now;
  ++loads_;
  return corpus_;
}

std::int64_t SearchCorpusCache::loads() const {
  std::lock_guard lock(mutex_);
  return loads_;
}

}  // namespace mocarc::service
