// Copies every clip of one archive into another, across backends (SQLite to PostgreSQL and
// back, or SQLite to SQLite), without re-encoding: the codec's header, blocks and models go
// over byte for byte, with the clip's record (its ingest time included) and search features.
// Each clip is one transaction in the destination, so an interrupted copy leaves whole clips;
// run again, it skips the clips already there with the same source.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "core/error.h"
#include "store/archive.h"

namespace mocarc::service {

struct CopySummary {
  std::int64_t copied = 0;
  std::int64_t already_there = 0;  // same collection, name and source hash
  std::int64_t frames = 0;
};

// `on_clip` (optional) hears each clip as it is done: "cmu/07_01".
Result<CopySummary> copy_archive(store::Archive& source, store::Archive& destination,
                                 const std::function<void(const std::string&)>& on_clip = {});

}  // namespace mocarc::service
