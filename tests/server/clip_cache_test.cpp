#include "server/clip_cache.h"

#include <gtest/gtest.h>

#include <thread>

namespace mocarc::server {
namespace {

std::shared_ptr<const CachedClip> head_of(std::int64_t id, std::size_t header_bytes,
                                          std::vector<store::BlockSpan> spans = {}) {
  store::ClipPayload head;
  head.record.id = id;
  head.record.name = "clip" + std::to_string(id);
  head.record.frames = 30;
  head.header.assign(header_bytes, static_cast<std::uint8_t>(id));
  head.blocks.push_back({"a", 0, 1, Bytes(1000, 1)});  // never kept
  return make_cached_clip(std::move(head), spans);
}

TEST(ClipCache, EntriesHoldHeadsWithoutBlocks) {
  auto clip = head_of(1, 500);
  EXPECT_TRUE(clip->head.blocks.empty());
  EXPECT_GE(clip->bytes, 500u);
  EXPECT_LT(clip->bytes, 2000u);
  EXPECT_NE(clip->header_checksum, head_of(2, 500)->header_checksum);
}

TEST(ClipCache, TilesAreTheFinestStreamWhenItCoversTheClip) {
  // 30 frames: stream "a" in blocks of 10, stream "b" whole.
  auto tiled = head_of(1, 10, {{"a", 0, 10}, {"a", 10, 10}, {"a", 20, 10}, {"b", 0, 30}});
  ASSERT_EQ(tiled->tiles.size(), 3u);
  EXPECT_EQ(tiled->tiles[1].first_frame, 10);
  EXPECT_EQ(tiled->tiles[2].frame_count, 10);
  EXPECT_TRUE(head_of(2, 10, {{"a", 0, 10}, {"a", 20, 10}})->tiles.empty()) << "a gap";
  EXPECT_TRUE(head_of(3, 10, {{"a", 0, 10}, {"a", 10, 10}})->tiles.empty()) << "short";
  EXPECT_TRUE(head_of(4, 10, {})->tiles.empty());
}

TEST(ClipCache, CountsHitsAndMisses) {
  ClipCache cache(1 << 20);
  EXPECT_EQ(cache.find(1), nullptr);
  cache.insert(head_of(1, 100));
  auto found = cache.find(1);
  ASSERT_NE(found, nullptr);
  EXPECT_EQ(found->head.record.name, "clip1");
  const CacheStats stats = cache.stats();
  EXPECT_EQ(stats.hits, 1u);
  EXPECT_EQ(stats.misses, 1u);
  EXPECT_EQ(stats.entries, 1u);
  EXPECT_EQ(stats.bytes, found->bytes);
}

TEST(ClipCache, EvictsTheLeastRecentlyUsedBeyondItsBound) {
  const std::size_t entry = head_of(0, 4000)->bytes;
  ClipCache cache(3 * entry + entry / 2);  // room for three
  for (std::int64_t id = 1; id <= 3; ++id) cache.insert(head_of(id, 4000));
  ASSERT_NE(cache.find(1), nullptr);  // 1 is now the most recently used; 2 the least
  cache.insert(head_of(4, 4000));
  EXPECT_EQ(cache.find(2), nullptr);
  EXPECT_NE(cache.find(1), nullptr);
  EXPECT_NE(cache.find(3), nullptr);
  EXPECT_NE(cache.find(4), nullptr);
  const CacheStats stats = cache.stats();
  EXPECT_EQ(stats.entries, 3u);
  EXPECT_EQ(stats.evictions, 1u);
  EXPECT_LE(stats.bytes, stats.capacity_bytes);
}

TEST(ClipCache, ReplacesAnEntryAndSkipsOneLargerThanTheBound) {
  ClipCache cache(10000);
  cache.insert(head_of(1, 100));
  const std::size_t before = cache.stats().bytes;
  cache.insert(head_of(1, 2000));
  EXPECT_EQ(cache.stats().entries, 1u);
  EXPECT_GT(cache.stats().bytes, before);
  EXPECT_EQ(cache.find(1)->head.header.size(), 2000u);
  cache.insert(head_of(2, 20000));
  EXPECT_EQ(cache.find(2), nullptr);
  EXPECT_NE(cache.find(1), nullptr);
  ClipCache none(0);
  none.insert(head_of(1, 10));
  EXPECT_EQ(none.find(1), nullptr);
}

TEST(ClipCache, EvictedEntriesStayValidForTheirHolders) {
  ClipCache cache(head_of(0, 100)->bytes + 10);
  cache.insert(head_of(1, 100));
  auto held = cache.find(1);
  cache.insert(head_of(2, 100));
  EXPECT_EQ(cache.find(1), nullptr);
  ASSERT_NE(held, nullptr);
  EXPECT_EQ(held->head.header.size(), 100u);
}

TEST(TileCache, KeysByClipAndFirstFrameAndCountsDecodedBytes) {
  service::DecodedFrames frames;
  frames.clip.joint_count = 3;
  frames.clip.translated_joints = {0};
  frames.clip.resize(100);
  frames.rows.assign(100 * 12, 0.0);
  const std::size_t bytes = decoded_bytes(frames);
  EXPECT_GE(bytes, 100u * (3 * sizeof(Eigen::Quaterniond) + sizeof(Eigen::Vector3d) +
                           12 * sizeof(double)));
  TileCache tiles(2 * bytes + bytes / 2);
  auto shared = std::make_shared<const service::DecodedFrames>(frames);
  tiles.insert({1, 0}, shared, bytes);
  tiles.insert({1, 100}, shared, bytes);
  EXPECT_NE(tiles.find({1, 0}), nullptr);
  EXPECT_EQ(tiles.find({2, 0}), nullptr);
  tiles.insert({2, 0}, shared, bytes);  // evicts {1, 100}
  EXPECT_EQ(tiles.find({1, 100}), nullptr);
  EXPECT_EQ(tiles.stats().entries, 2u);
}

TEST(ClipCache, ManyThreads) {
  ClipCache cache(20 * head_of(0, 256)->bytes);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&cache, t] {
      for (int i = 0; i < 2000; ++i) {
        const std::int64_t id = (i * 7 + t) % 50;
        if (auto found = cache.find(id)) {
          EXPECT_EQ(found->head.record.id, id);
        } else {
          cache.insert(head_of(id, 256));
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  const CacheStats stats = cache.stats();
  EXPECT_EQ(stats.hits + stats.misses, 8000u);
  EXPECT_LE(stats.bytes, stats.capacity_bytes);
  EXPECT_LE(stats.entries, 20u);
}

}  // namespace
}  // namespace mocarc::server
