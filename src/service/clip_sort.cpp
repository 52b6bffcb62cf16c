#include "service/clip_sort.h"

#include <algorithm>
#include <array>
#include <string>
#include <utility>

namespace mocarc::service {

namespace {

constexpr std::array<std::pair<std::string_view, ClipSortKey>, 10> kKeys = {{
    {"collection", ClipSortKey::kCollection},
    {"name", ClipSortKey::kName},
    {"frames", ClipSortKey::kFrames},
    {"duration_s", ClipSortKey::kDurationS},
    {"fps", ClipSortKey::kFps},
    {"joints", ClipSortKey::kJoints},
    {"stored_bytes", ClipSortKey::kStoredBytes},
    {"ratio", ClipSortKey::kRatio},
    {"error_target", ClipSortKey::kErrorTarget},
    {"max_err", ClipSortKey::kMaxErr},
}};

double number_of(const store::ClipRecord& c, ClipSortKey key) {
  switch (key) {
    case ClipSortKey::kFrames:
      return static_cast<double>(c.frames);
    case ClipSortKey::kDurationS:
      return static_cast<double>(c.frames) * c.frame_time_s;
    case ClipSortKey::kFps:
      return c.frame_time_s > 0 ? 1.0 / c.frame_time_s : 0.0;
    case ClipSortKey::kJoints:
      return c.joints;
    case ClipSortKey::kStoredBytes:
      return static_cast<double>(c.stored_bytes);
    case ClipSortKey::kRatio:
      return c.stored_bytes > 0 ? static_cast<double>(c.raw_f32_bytes) / c.stored_bytes : 0.0;
    case ClipSortKey::kErrorTarget:
      return c.error_target;
    case ClipSortKey::kMaxErr:
      return c.max_err;
    case ClipSortKey::kCollection:
    case ClipSortKey::kName:
      break;
  }
  return 0.0;
}

// Negative, zero or positive as a sorts before, with or after b on the key (ascending).
int compare(const store::ClipRecord& a, const store::ClipRecord& b, ClipSortKey key) {
  if (key == ClipSortKey::kCollection) return a.collection.compare(b.collection);
  if (key == ClipSortKey::kName) return a.name.compare(b.name);
  const double x = number_of(a, key);
  const double y = number_of(b, key);
  return x < y ? -1 : (y < x ? 1 : 0);
}

}  // namespace

Result<ClipSort> parse_clip_sort(std::string_view text) {
  ClipSort sort;
  std::string_view name = text;
  if (!name.empty() && name.front() == '-') {
    sort.descending = true;
    name.remove_prefix(1);
  }
  for (const auto& [key_name, key] : kKeys) {
    if (name == key_name) {
      sort.key = key;
      return sort;
    }
  }
  std::string keys;
  for (const auto& entry : kKeys) keys += (keys.empty() ? "" : ", ") + std::string(entry.first);
  return make_error(ErrorCode::kUsage, "sort '" + std::string(text) + "': expected one of " + keys +
                                           ", with a leading '-' for descending order");
}

void sort_clips(std::vector<store::ClipRecord>& clips, const ClipSort& sort) {
  std::stable_sort(clips.begin(), clips.end(),
                   [&](const store::ClipRecord& a, const store::ClipRecord& b) {
                     const int order = compare(a, b, sort.key);
                     return sort.descending ? order > 0 : order < 0;
                   });
}

}  // namespace mocarc::service
