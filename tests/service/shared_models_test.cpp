// Ingest with pose models shared across clips: near-duplicate clips share, --shared-models off
// gives each clip its own, a clip ingested later reuses a stored model, and rm keeps a model
// while a clip uses it.
#include <gtest/gtest.h>

#include "io/bvh_reader.h"
#include "io/bvh_writer.h"
#include "service/ingest.h"
#include "support/test_support.h"

namespace mocarc::service {
namespace {

namespace fs = std::filesystem;

// Two overlapping cuts of one walk: near duplicates.
void write_near_duplicates(const fs::path& dir) {
  auto m = io::read_bvh_file(test::data_file("dataset-1_walk_normal_002.bvh").string());
  ASSERT_TRUE(m.ok());
  const std::size_t F = m->clip.frame_count;
  fs::create_directories(dir);
  test::write_text(dir / "walk_a.bvh", io::write_bvh(m->skeleton, m->clip.slice(0, F - 20)));
  test::write_text(dir / "walk_b.bvh", io::write_bvh(m->skeleton, m->clip.slice(20, F - 20)));
}

IngestOptions at_distortion(bool shared) {
  IngestOptions options;
  options.target = *TargetSpec::parse_options("", "5");
  options.shared_models = shared;
  options.jobs = 1;  // the second clip sees the first one's model
  return options;
}

std::int64_t count_models(store::Archive& archive) {
  auto models = archive.list_models(1000);
  EXPECT_TRUE(models.ok());
  return models.ok() ? static_cast<std::int64_t>(models->size()) : -1;
}

TEST(SharedModels, NearDuplicateClipsShareOneModelUnlessSharingIsOff) {
  test::TempDir dir;
  write_near_duplicates(dir.path() / "src");
  std::int64_t bytes[2] = {0, 0};
  for (bool shared : {true, false}) {
    auto archive = store::Archive::open(":memory:");
    ASSERT_TRUE(archive.ok());
    const IngestSummary s =
        ingest(**archive, {(dir.path() / "src").string()}, at_distortion(shared));
    ASSERT_EQ(s.failed, 0) << (s.files.empty() ? "" : s.files[0].reason);
    ASSERT_EQ(s.archived, 2);
    EXPECT_EQ(count_models(**archive), shared ? 1 : 2);
    auto report = (*archive)->report();
    ASSERT_TRUE(report.ok());
    bytes[shared ? 0 : 1] = report->stored_bytes;
    // The summary divides a shared model among its clips as the report does, though the first
    // clip alone held it when it was committed.
    EXPECT_EQ(s.stored_bytes, report->stored_bytes) << shared;
  }
  EXPECT_LT(bytes[0], bytes[1]);
}

TEST(SharedModels, AClipIngestedLaterReusesAStoredModelAndRmKeepsItWhileUsed) {
  test::TempDir dir;
  write_near_duplicates(dir.path() / "src");
  fs::create_directories(dir.path() / "first");
  fs::create_directories(dir.path() / "later");
  fs::rename(dir.path() / "src" / "walk_a.bvh", dir.path() / "first" / "walk_a.bvh");
  fs::rename(dir.path() / "src" / "walk_b.bvh", dir.path() / "later" / "walk_b.bvh");
  const std::string db = (dir.path() / "archive.db").string();
  {
    auto archive = store::Archive::open(db);
    ASSERT_TRUE(archive.ok());
    ASSERT_EQ(ingest(**archive, {(dir.path() / "first").string()}, at_distortion(true)).archived,
              1);
  }
  auto archive = store::Archive::open(db);  // a new process, as it were
  ASSERT_TRUE(archive.ok());
  ASSERT_EQ(ingest(**archive, {(dir.path() / "later").string()}, at_distortion(true)).archived, 1);
  EXPECT_EQ(count_models(**archive), 1);
  auto a = (*archive)->resolve_clip("walk_a");
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE((*archive)->remove_clip(a->id).ok());
  EXPECT_EQ(count_models(**archive), 1);  // walk_b still uses it
  auto b = (*archive)->resolve_clip("walk_b");
  ASSERT_TRUE(b.ok());
  auto payload = (*archive)->load_clip(b->id, 0, b->frames);
  ASSERT_TRUE(payload.ok()) << payload.error().message;
  EXPECT_EQ(payload->models.size(), 1u);
  ASSERT_TRUE((*archive)->remove_clip(b->id).ok());
  EXPECT_EQ(count_models(**archive), 0);
}

}  // namespace
}  // namespace mocarc::service
