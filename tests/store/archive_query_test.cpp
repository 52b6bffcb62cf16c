// Archive::query_clips and Archive::load_blocks (store/archive_query.cpp), on :memory: archives
// and a file where the test needs a second connection.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <set>

#include "core/blob.h"
#include "core/hash.h"
#include "store/archive.h"
#include "store/clip_index.h"
#include "support/test_support.h"

namespace mocarc::store {
namespace {

using motion::ChannelType;

motion::Skeleton chain(int joints, double stretch) {
  motion::Skeleton s;
  for (int i = 0; i < joints; ++i) {
    motion::Joint j;
    j.name = "j" + std::to_string(i);
    j.parent = i - 1;
    j.offset = Eigen::Vector3d(0.0, stretch * i, 0.0);
    j.channels = {ChannelType::kZrotation, ChannelType::kXrotation, ChannelType::kYrotation};
    s.joints.push_back(j);
  }
  return s;
}

Bytes framed(BlobKind kind, std::size_t size, std::uint8_t seed) {
  Bytes payload(size);
  for (std::size_t i = 0; i < size; ++i) payload[i] = static_cast<std::uint8_t>(seed + 3 * i);
  return frame_blob(kind, 1, payload);
}

// A clip of `frames` frames in blocks of 10 per stream ("a" and "b").
NewClip make_clip(const std::string& collection, const std::string& name,
                  const motion::Skeleton& skeleton, std::int64_t frames) {
  NewClip clip;
  ClipRecord& r = clip.record;
  r.collection = collection;
  r.name = name;
  r.source_path = name + ".bvh";
  r.source_format = "bvh";
  r.source_hash = content_hash_hex(std::string_view(name));
  r.frames = frames;
  r.frame_time_s = 1.0 / 30.0;
  r.channels = skeleton.channel_count();
  r.raw_f32_bytes = 4 * r.channels * frames;
  r.codec = "reference";
  r.error_target_kind = "tolerance";
  r.error_target = 0.01;
  clip.skeleton = skeleton;
  clip.header = framed(BlobKind::kReferenceHeader, 16, 1);
  for (const char* stream : {"a", "b"}) {
    for (std::int64_t first = 0; first < frames; first += 10) {
      clip.blocks.push_back(
          {stream, first, std::min<std::int64_t>(10, frames - first),
           framed(BlobKind::kReferenceBlock, 20, static_cast<std::uint8_t>(first))});
    }
  }
  return clip;
}

class ArchiveQueryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto opened = Archive::open(":memory:");
    ASSERT_TRUE(opened.ok()) << opened.error().message;
    archive = std::move(*opened);
    const motion::Skeleton small = chain(3, 1.0), large = chain(5, 2.0);
    for (const auto& [collection, name, skeleton, frames] :
         std::vector<std::tuple<std::string, std::string, motion::Skeleton, std::int64_t>>{
             {"walks", "a/run_01", small, 25},
             {"walks", "b/jump", small, 100},
             {"walks", "b/run_03", large, 60},
             {"other", "run_02", large, 50}}) {
      auto id = archive->insert_clip(make_clip(collection, name, skeleton, frames), false);
      ASSERT_TRUE(id.ok()) << id.error().message;
      ids[name] = *id;
    }
  }

  std::vector<std::string> names(const ClipQuery& query) {
    auto page = archive->query_clips(query);
    EXPECT_TRUE(page.ok()) << page.error().message;
    std::vector<std::string> out;
    if (page) {
      for (const ClipRecord& r : page->clips) out.push_back(r.name);
    }
    return out;
  }

  std::unique_ptr<Archive> archive;
  std::map<std::string, std::int64_t> ids;
};

using Names = std::vector<std::string>;

TEST_F(ArchiveQueryTest, NoFilterListsWhatListClipsLists) {
  auto page = archive->query_clips({});
  ASSERT_TRUE(page.ok()) << page.error().message;
  auto listed = archive->list_clips(std::nullopt);
  ASSERT_TRUE(listed.ok());
  ASSERT_EQ(page->clips.size(), listed->size());
  EXPECT_EQ(page->total, 4);
  for (std::size_t i = 0; i < listed->size(); ++i) {
    EXPECT_EQ(page->clips[i].id, (*listed)[i].id);
    EXPECT_EQ(page->clips[i].name, (*listed)[i].name);
    EXPECT_EQ(page->clips[i].stored_bytes, (*listed)[i].stored_bytes);
    EXPECT_EQ(page->clips[i].skeleton_id, (*listed)[i].skeleton_id);
  }
  // By collection, then name.
  EXPECT_EQ(names({}), (Names{"run_02", "a/run_01", "b/jump", "b/run_03"}));
}

TEST_F(ArchiveQueryTest, EachFilter) {
  ClipQuery q;
  q.collection = "walks";
  EXPECT_EQ(names(q), (Names{"a/run_01", "b/jump", "b/run_03"}));

  q = {};
  q.name_glob = "*run*";
  EXPECT_EQ(names(q), (Names{"run_02", "a/run_01", "b/run_03"}));
  q.name_glob = "b/*";
  EXPECT_EQ(names(q), (Names{"b/jump", "b/run_03"}));
  q.name_glob = "run_0?";
  EXPECT_EQ(names(q), (Names{"run_02"}));
  q.name_glob = "*_0[13]";
  EXPECT_EQ(names(q), (Names{"a/run_01", "b/run_03"}));
  q.name_glob = "[^ab]*";
  EXPECT_EQ(names(q), (Names{"run_02"}));
  q.name_glob = "B/*";  // case-sensitive
  EXPECT_EQ(names(q), Names{});

  q = {};
  auto small = archive->resolve_clip("b/jump");
  ASSERT_TRUE(small.ok());
  q.skeleton_id = small->skeleton_id;
  EXPECT_EQ(names(q), (Names{"a/run_01", "b/jump"}));

  q = {};
  q.min_frames = 50;  // inclusive
  EXPECT_EQ(names(q), (Names{"run_02", "b/jump", "b/run_03"}));
  q.max_frames = 60;  // inclusive
  EXPECT_EQ(names(q), (Names{"run_02", "b/run_03"}));

  q = {};
  q.collection = "walks";
  q.name_glob = "*run*";
  q.max_frames = 30;
  EXPECT_EQ(names(q), (Names{"a/run_01"}));
}

TEST_F(ArchiveQueryTest, LimitAndOffsetPageAfterFiltering) {
  ClipQuery q;
  q.name_glob = "*run*";
  q.limit = 2;
  auto first = archive->query_clips(q);
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(first->total, 3);
  ASSERT_EQ(first->clips.size(), 2u);
  EXPECT_EQ(first->clips[0].name, "run_02");
  q.offset = 2;
  auto second = archive->query_clips(q);
  ASSERT_TRUE(second.ok());
  EXPECT_EQ(second->total, 3);
  ASSERT_EQ(second->clips.size(), 1u);
  EXPECT_EQ(second->clips[0].name, "b/run_03");
  q.offset = 10;
  EXPECT_EQ(names(q), Names{});
  q.offset = 0;
  q.limit = 0;
  auto none = archive->query_clips(q);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->clips.empty());
  EXPECT_EQ(none->total, 3);
}

TEST_F(ArchiveQueryTest, UnknownCollectionIsNotFound) {
  ClipQuery q;
  q.collection = "nosuch";
  auto page = archive->query_clips(q);
  ASSERT_FALSE(page.ok());
  EXPECT_EQ(page.error().code, ErrorCode::kNotFound);
  EXPECT_NE(page.error().message.find("nosuch"), std::string::npos);
}

TEST(ClipQueryValidate, RefusesWhatCannotMeanAnything) {
  struct Case {
    ClipQuery query;
    std::string says;
  };
  std::vector<Case> bad;
  ClipQuery q;
  q.name_glob = "run[0-9";
  bad.push_back({q, "'[' at character 4 has no closing ']'"});
  q.name_glob = "x[]";  // a ']' first in the set belongs to it, so this set never closes
  bad.push_back({q, "no closing"});
  q.name_glob = "";
  bad.push_back({q, "empty"});
  q = {};
  q.collection = "";
  bad.push_back({q, "collection"});
  q = {};
  q.min_frames = -1;
  bad.push_back({q, "negative"});
  q = {};
  q.limit = -5;
  bad.push_back({q, "limit"});
  q = {};
  q.offset = -1;
  bad.push_back({q, "offset"});
  q = {};
  q.min_frames = 10;
  q.max_frames = 9;
  bad.push_back({q, "above"});
  for (const Case& c : bad) {
    const Status status = c.query.validate();
    ASSERT_FALSE(status.ok()) << c.says;
    EXPECT_EQ(status.error().code, ErrorCode::kUsage);
    EXPECT_NE(status.error().message.find(c.says), std::string::npos) << status.error().message;
  }
  for (const char* glob : {"*", "a?c", "[]]", "[^]]x", "[a-z]*", "run_0[13]", "x]"}) {
    q = {};
    q.name_glob = glob;
    EXPECT_TRUE(q.validate().ok()) << glob;
  }
  q = {};
  q.min_frames = 5;
  q.max_frames = 5;
  q.limit = 0;
  EXPECT_TRUE(q.validate().ok());
}

TEST_F(ArchiveQueryTest, LoadBlocksReadsOnlyTheOverlappingBlocks) {
  const std::int64_t id = ids["b/jump"];           // 100 frames, blocks of 10 in streams a and b
  auto blocks = archive->load_blocks(id, 15, 20);  // frames 15..34: blocks 10, 20, 30
  ASSERT_TRUE(blocks.ok()) << blocks.error().message;
  ASSERT_EQ(blocks->size(), 6u);
  for (const StoredBlock& b : *blocks) {
    EXPECT_LT(b.first_frame, 35);
    EXPECT_GT(b.first_frame + b.frame_count, 15);
  }
  EXPECT_EQ((*blocks)[0].stream, "a");
  EXPECT_EQ((*blocks)[0].first_frame, 10);
  EXPECT_EQ((*blocks)[5].stream, "b");
  EXPECT_EQ((*blocks)[5].first_frame, 30);
  // The same blocks, byte for byte, as load_clip gives for that range.
  auto payload = archive->load_clip(id, 15, 20);
  ASSERT_TRUE(payload.ok());
  ASSERT_EQ(payload->blocks.size(), blocks->size());
  for (std::size_t i = 0; i < blocks->size(); ++i) {
    EXPECT_EQ(payload->blocks[i].payload, (*blocks)[i].payload);
  }

  auto past_end = archive->load_blocks(id, 100, 5);
  ASSERT_TRUE(past_end.ok());
  EXPECT_TRUE(past_end->empty());
  auto empty = archive->load_blocks(id, 3, 0);
  ASSERT_TRUE(empty.ok());
  EXPECT_TRUE(empty->empty());

  auto missing = archive->load_blocks(999, 0, 10);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  auto negative = archive->load_blocks(id, -1, 10);
  ASSERT_FALSE(negative.ok());
  EXPECT_EQ(negative.error().code, ErrorCode::kUsage);
  ASSERT_TRUE(archive->remove_clip(id).ok());
  auto removed = archive->load_blocks(id, 0, 10);
  ASSERT_FALSE(removed.ok());
  EXPECT_EQ(removed.error().code, ErrorCode::kNotFound);
}

TEST(ArchiveLoadBlocks, ADamagedBlockIsCorrupt) {
  test::TempDir dir;
  const std::string path = (dir / "a.db").string();
  std::int64_t id = 0;
  {
    auto archive = Archive::open(path);
    ASSERT_TRUE(archive.ok()) << archive.error().message;
    auto inserted = (*archive)->insert_clip(make_clip("c", "n", chain(2, 1.0), 30), false);
    ASSERT_TRUE(inserted.ok()) << inserted.error().message;
    id = *inserted;
  }
  // Zeroes the bytes of block (b, 10) inside the clip's body, where its index says they are.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* q = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT block_index, length(body) FROM clips", -1, &q, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(q), SQLITE_ROW);
  const auto* bytes = static_cast<const std::uint8_t*>(sqlite3_column_blob(q, 0));
  auto index =
      decode_clip_index(ByteView(bytes, static_cast<std::size_t>(sqlite3_column_bytes(q, 0))),
                        sqlite3_column_int64(q, 1), "test");
  sqlite3_finalize(q);
  ASSERT_TRUE(index.ok()) << index.error().message;
  bool zeroed = false;
  for (const IndexedBlock& b : index->blocks) {
    if (b.stream != "b" || b.first_frame != 10) continue;
    sqlite3_blob* blob = nullptr;
    ASSERT_EQ(sqlite3_blob_open(db, "main", "clips", "body", id, 1, &blob), SQLITE_OK);
    const std::vector<std::uint8_t> zeros(static_cast<std::size_t>(b.size), 0);
    EXPECT_EQ(sqlite3_blob_write(blob, zeros.data(), static_cast<int>(b.size),
                                 static_cast<int>(b.offset)),
              SQLITE_OK);
    sqlite3_blob_close(blob);
    zeroed = true;
  }
  ASSERT_TRUE(zeroed);
  sqlite3_close(db);
  auto archive = Archive::open(path);
  ASSERT_TRUE(archive.ok());
  auto intact = (*archive)->load_blocks(id, 0, 10);
  EXPECT_TRUE(intact.ok());
  auto damaged = (*archive)->load_blocks(id, 5, 10);
  ASSERT_FALSE(damaged.ok());
  EXPECT_EQ(damaged.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(damaged.error().message.find("stream 'b', frame 10"), std::string::npos)
      << damaged.error().message;
}

}  // namespace
}  // namespace mocarc::store
