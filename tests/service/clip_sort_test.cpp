#include "service/clip_sort.h"

#include <gtest/gtest.h>

namespace mocarc::service {
namespace {

store::ClipRecord clip(std::string collection, std::string name, std::int64_t frames,
                       double frame_time_s, std::int64_t raw, std::int64_t stored) {
  store::ClipRecord c;
  c.collection = std::move(collection);
  c.name = std::move(name);
  c.frames = frames;
  c.frame_time_s = frame_time_s;
  c.raw_f32_bytes = raw;
  c.stored_bytes = stored;
  return c;
}

std::vector<std::string> names(const std::vector<store::ClipRecord>& clips) {
  std::vector<std::string> out;
  for (const auto& c : clips) out.push_back(c.name);
  return out;
}

TEST(ClipSort, ParsesKeysAndDirection) {
  auto up = parse_clip_sort("frames");
  ASSERT_TRUE(up.ok());
  EXPECT_EQ(up->key, ClipSortKey::kFrames);
  EXPECT_FALSE(up->descending);
  auto down = parse_clip_sort("-stored_bytes");
  ASSERT_TRUE(down.ok());
  EXPECT_EQ(down->key, ClipSortKey::kStoredBytes);
  EXPECT_TRUE(down->descending);
}

TEST(ClipSort, AnUnknownKeyIsAUsageErrorThatListsTheKeys) {
  for (const char* bad : {"", "-", "size", "--frames", "Frames"}) {
    auto parsed = parse_clip_sort(bad);
    ASSERT_FALSE(parsed.ok()) << bad;
    EXPECT_EQ(parsed.error().code, ErrorCode::kUsage);
    EXPECT_NE(parsed.error().message.find("stored_bytes"), std::string::npos);
  }
}

TEST(ClipSort, SortsByDerivedFiguresAndKeepsListingOrderOnTies) {
  // Listing order (collection, then name): a, b, c, d.
  std::vector<store::ClipRecord> clips = {
      clip("cmu", "a", 120, 1.0 / 120, 1000, 100),  // 1 s, ratio 10
      clip("cmu", "b", 60, 1.0 / 30, 1000, 50),     // 2 s, ratio 20
      clip("cmu", "c", 120, 1.0 / 120, 1000, 250),  // 1 s, ratio 4
      clip("xia", "d", 30, 1.0 / 30, 1000, 0),      // 1 s, no stored bytes: ratio 0
  };
  auto sorted = [&](const char* key) {
    auto list = clips;
    sort_clips(list, *parse_clip_sort(key));
    return names(list);
  };
  EXPECT_EQ(sorted("ratio"), (std::vector<std::string>{"d", "c", "a", "b"}));
  EXPECT_EQ(sorted("-ratio"), (std::vector<std::string>{"b", "a", "c", "d"}));
  EXPECT_EQ(sorted("-duration_s"), (std::vector<std::string>{"b", "a", "c", "d"}));
  EXPECT_EQ(sorted("frames"), (std::vector<std::string>{"d", "b", "a", "c"}));
  EXPECT_EQ(sorted("-fps"), (std::vector<std::string>{"a", "c", "b", "d"}));
  EXPECT_EQ(sorted("-collection"), (std::vector<std::string>{"d", "a", "b", "c"}));
  EXPECT_EQ(sorted("-name"), (std::vector<std::string>{"d", "c", "b", "a"}));
}

}  // namespace
}  // namespace mocarc::service
