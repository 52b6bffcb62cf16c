// The order of a clip listing other than `ls`'s (collection, then name): the server's
// /clips?sort=KEY (ascending) or sort=-KEY (descending), for the catalogue's sortable columns.
#pragma once

#include <string_view>
#include <vector>

#include "core/error.h"
#include "store/archive.h"

namespace mocarc::service {

enum class ClipSortKey {
  kCollection,
  kName,
  kFrames,
  kDurationS,
  kFps,
  kJoints,
  kStoredBytes,
  kRatio,  // raw_f32_bytes / stored_bytes
  kErrorTarget,
  kMaxErr,
};

struct ClipSort {
  ClipSortKey key = ClipSortKey::kName;
  bool descending = false;
};

// "frames", "-stored_bytes" ...: the keys are clip_json's field names (and `duration_s`,
// `ratio`); anything else is a kUsage error that lists them.
Result<ClipSort> parse_clip_sort(std::string_view text);

// Stable; clips equal on the key stay in listing order (collection, then name).
void sort_clips(std::vector<store::ClipRecord>& clips, const ClipSort& sort);

}  // namespace mocarc::service
