#include "service/clip_filter.h"

#include <gtest/gtest.h>

namespace mocarc::service {
namespace {

TEST(ClipFilter, EmptyTextIsNoFilter) {
  auto query = parse_clip_filter({}, FilterSpelling::kFlags);
  ASSERT_TRUE(query.ok()) << query.error().message;
  EXPECT_FALSE(query->collection);
  EXPECT_FALSE(query->name_glob);
  EXPECT_FALSE(query->skeleton_id);
  EXPECT_FALSE(query->min_frames);
  EXPECT_FALSE(query->max_frames);
  EXPECT_FALSE(query->limit);
  EXPECT_EQ(query->offset, 0);
}

TEST(ClipFilter, ReadsEveryField) {
  ClipFilterText text;
  text.collection = "cmu";
  text.name = "07_*";
  text.skeleton = "3";
  text.min_frames = "120";
  text.max_frames = "9000";
  text.limit = "0";
  text.offset = "40";
  auto query = parse_clip_filter(text, FilterSpelling::kQueryParameters);
  ASSERT_TRUE(query.ok()) << query.error().message;
  EXPECT_EQ(query->collection, "cmu");
  EXPECT_EQ(query->name_glob, "07_*");
  EXPECT_EQ(query->skeleton_id, 3);
  EXPECT_EQ(query->min_frames, 120);
  EXPECT_EQ(query->max_frames, 9000);
  EXPECT_EQ(query->limit, 0);
  EXPECT_EQ(query->offset, 40);
}

TEST(ClipFilter, BadNumbersAreUsageErrorsThatNameTheField) {
  const std::pair<std::string ClipFilterText::*, std::string> fields[] = {
      {&ClipFilterText::skeleton, "skeleton"},
      {&ClipFilterText::min_frames, "min-frames"},
      {&ClipFilterText::max_frames, "max-frames"},
      {&ClipFilterText::limit, "limit"},
      {&ClipFilterText::offset, "offset"}};
  for (const auto& [field, flag] : fields) {
    for (const char* value :
         {"abc", "-1", "+3", "1.5", " 7", "7 ", "1e3", "0x10", "99999999999999999999"}) {
      ClipFilterText text;
      text.*field = value;
      auto as_flags = parse_clip_filter(text, FilterSpelling::kFlags);
      ASSERT_FALSE(as_flags.ok()) << flag << " " << value;
      EXPECT_EQ(as_flags.error().code, ErrorCode::kUsage);
      EXPECT_NE(as_flags.error().message.find("--" + flag + " '" + value + "'"), std::string::npos)
          << as_flags.error().message;
      auto as_params = parse_clip_filter(text, FilterSpelling::kQueryParameters);
      ASSERT_FALSE(as_params.ok());
      std::string param = flag;
      for (char& ch : param) {
        if (ch == '-') ch = '_';
      }
      EXPECT_EQ(as_params.error().message.rfind(param + " '", 0), 0u) << as_params.error().message;
    }
  }
}

TEST(ClipFilter, RangeAndGlobAreChecked) {
  ClipFilterText text;
  text.min_frames = "10";
  text.max_frames = "9";
  auto reversed = parse_clip_filter(text, FilterSpelling::kFlags);
  ASSERT_FALSE(reversed.ok());
  EXPECT_EQ(reversed.error().message, "--min-frames 10 is above --max-frames 9");

  text = {};
  text.name = "walk[";
  auto glob = parse_clip_filter(text, FilterSpelling::kQueryParameters);
  ASSERT_FALSE(glob.ok());
  EXPECT_EQ(glob.error().code, ErrorCode::kUsage);
  EXPECT_NE(glob.error().message.find("walk["), std::string::npos) << glob.error().message;

  text.name = "walk[0-9]*";
  EXPECT_TRUE(parse_clip_filter(text, FilterSpelling::kQueryParameters).ok());
}

}  // namespace
}  // namespace mocarc::service
