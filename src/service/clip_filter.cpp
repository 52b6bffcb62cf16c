#include "service/clip_filter.h"

#include <charconv>

namespace mocarc::service {

namespace {

std::string field_name(std::string_view query_parameter, FilterSpelling spelling) {
  if (spelling == FilterSpelling::kQueryParameters) return std::string(query_parameter);
  std::string flag = "--" + std::string(query_parameter);
  for (char& ch : flag) {
    if (ch == '_') ch = '-';
  }
  return flag;
}

// `value` as a non-negative decimal integer, or nothing when it is empty.
Result<std::optional<std::int64_t>> parse_count(const std::string& value,
                                                std::string_view query_parameter,
                                                FilterSpelling spelling) {
  if (value.empty()) return std::optional<std::int64_t>();
  std::int64_t number = 0;
  const char* end = value.data() + value.size();
  const auto [stop, ec] = std::from_chars(value.data(), end, number);
  const bool digits_only = value.find_first_not_of("0123456789") == std::string::npos;
  if (!digits_only || ec != std::errc() || stop != end) {
    return make_error(ErrorCode::kUsage,
                      field_name(query_parameter, spelling) + " '" + value + "': expected " +
                          (digits_only ? "a number below 2^63" : "a non-negative whole number"));
  }
  return std::optional<std::int64_t>(number);
}

}  // namespace

Result<store::ClipQuery> parse_clip_filter(const ClipFilterText& text, FilterSpelling spelling) {
  store::ClipQuery query;
  if (!text.collection.empty()) query.collection = text.collection;
  if (!text.name.empty()) query.name_glob = text.name;
  auto number = [&](const std::string& value, std::string_view name,
                    std::optional<std::int64_t>& out) -> Status {
    auto parsed = parse_count(value, name, spelling);
    if (!parsed) return parsed.error();
    out = *parsed;
    return Status::success();
  };
  MOCARC_RETURN_IF_ERROR(number(text.skeleton, "skeleton", query.skeleton_id));
  MOCARC_RETURN_IF_ERROR(number(text.min_frames, "min_frames", query.min_frames));
  MOCARC_RETURN_IF_ERROR(number(text.max_frames, "max_frames", query.max_frames));
  MOCARC_RETURN_IF_ERROR(number(text.limit, "limit", query.limit));
  std::optional<std::int64_t> offset;
  MOCARC_RETURN_IF_ERROR(number(text.offset, "offset", offset));
  query.offset = offset.value_or(0);
  if (query.min_frames && query.max_frames && *query.min_frames > *query.max_frames) {
    return make_error(ErrorCode::kUsage,
                      field_name("min_frames", spelling) + " " + text.min_frames + " is above " +
                          field_name("max_frames", spelling) + " " + text.max_frames);
  }
  if (query.name_glob) {
    store::ClipQuery glob_only;
    glob_only.name_glob = query.name_glob;
    const Status glob = glob_only.validate();
    if (!glob.ok()) {
      return make_error(ErrorCode::kUsage,
                        field_name("name", spelling) + ": " + glob.error().message);
    }
  }
  MOCARC_RETURN_IF_ERROR(query.validate());
  return query;
}

}  // namespace mocarc::service
