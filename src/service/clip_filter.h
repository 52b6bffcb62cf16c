// The clip filter as users write it: `mocarc ls` flags and the server's /clips query parameters
// go through the same parser, so that both read values the same way and refuse the same
// mistakes (store::ClipQuery says what each field means).
#pragma once

#include <string>

#include "core/error.h"
#include "store/archive.h"

namespace mocarc::service {

// Each value as typed; an empty string is a filter not given.
struct ClipFilterText {
  std::string collection;
  std::string name;  // a glob
  std::string skeleton;
  std::string min_frames;
  std::string max_frames;
  std::string limit;
  std::string offset;
};

// How messages name the fields: `--min-frames` on the command line, `min_frames` in a URL.
enum class FilterSpelling { kFlags, kQueryParameters };

// Numbers are non-negative decimal integers; a bad value is a kUsage error that names it.
Result<store::ClipQuery> parse_clip_filter(const ClipFilterText& text, FilterSpelling spelling);

}  // namespace mocarc::service
