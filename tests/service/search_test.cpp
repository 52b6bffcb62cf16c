#include "service/search.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "io/bvh_writer.h"
#include "search/pose_features.h"
#include "service/ingest.h"
#include "service/search_corpus_cache.h"
#include "service/verify.h"
#include "support/synthetic_motion.h"
#include "support/test_support.h"

namespace mocarc::service {
namespace {

// An archive of a synthetic walk and wave with moved and mirrored copies, and a clip whose
// skeleton has no body roles, ingested once for the suite (reference codec: fast).
class SearchArchive : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    const auto s = test::synthetic_humanoid();
    const motion::Clip walk = test::synthetic_walk(s, 5);
    const motion::Clip wave = test::synthetic_wave(s, 5);
    const std::vector<std::pair<std::string, motion::Clip>> clips = {
        {"walk", walk},
        {"walk_moved", test::moved(walk, 75, {300, 0, -150})},
        {"walk_mirrored", test::mirrored(s, walk)},
        {"wave", wave},
        {"wave_moved", test::moved(wave, -120, {-80, 0, 500})},
        {"wave_mirrored", test::mirrored(s, wave)},
    };
    std::filesystem::create_directories(*dir_ / "src");
    for (const auto& [name, clip] : clips)
      test::write_text(*dir_ / "src" / (name + ".bvh"), io::write_bvh(s, clip));
    std::filesystem::copy_file(test::data_file("fixtures/sinusoidal.bvh"),
                               *dir_ / "src" / "sinusoidal.bvh");
    archive_ = store::Archive::open((*dir_ / "search.db").string()).value().release();
    IngestOptions options;
    options.codec = "reference";
    options.collection = "synthetic";
    options.jobs = 1;
    const IngestSummary summary = ingest(*archive_, {(*dir_ / "src").string()}, options);
    ASSERT_EQ(summary.archived, 7) << summary.error;
  }
  static void TearDownTestSuite() {
    delete archive_;
    delete dir_;
  }
  static SearchRequest like(const std::string& clip) {
    SearchRequest r;
    r.like = clip;
    return r;
  }
  static std::size_t rank_of(const SearchResult& r, const std::string& name) {
    for (const SearchHit& h : r.hits)
      if (h.name == name) return static_cast<std::size_t>(h.rank);
    return 1000;
  }
  static test::TempDir* dir_;
  static store::Archive* archive_;
};
test::TempDir* SearchArchive::dir_ = nullptr;
store::Archive* SearchArchive::archive_ = nullptr;

TEST_F(SearchArchive, AWholeClipFindsItsMovedCopyFirstAndItsMirrorNotBefore) {
  for (const std::string motion : {"walk", "wave"}) {
    SCOPED_TRACE(motion);
    auto result = search_archive(*archive_, like(motion));
    ASSERT_TRUE(result) << result.error().message;
    ASSERT_EQ(result->hits.size(), 5u);  // the rest, less the query and the clip without roles
    EXPECT_EQ(result->hits[0].name, motion + "_moved");
    EXPECT_GT(rank_of(*result, motion + "_mirrored"), 1u);
    EXPECT_EQ(rank_of(*result, motion), 1000u);  // not itself
    EXPECT_EQ(result->hits[0].first_frame, 0);
    EXPECT_EQ(result->hits[0].end_frame, 150);
  }
}

TEST_F(SearchArchive, IncludeSelfFindsTheQueryAtDistanceZero) {
  SearchRequest r = like("wave");
  r.include_self = true;
  r.frames = "30:60";
  auto result = search_archive(*archive_, r);
  ASSERT_TRUE(result) << result.error().message;
  ASSERT_FALSE(result->hits.empty());
  EXPECT_EQ(result->hits[0].distance, 0.0);
  EXPECT_TRUE(result->hits[0].name == "wave" || result->hits[0].name == "wave_moved");
  EXPECT_FALSE(result->whole_clip);
}

TEST_F(SearchArchive, ReindexStoresTheFeaturesIngestStored) {
  auto before = archive_->load_search_features(std::nullopt);
  ASSERT_TRUE(before);
  auto summary = reindex_archive(*archive_, std::nullopt, {});
  ASSERT_TRUE(summary) << summary.error().message;
  EXPECT_EQ(summary->clips, 7);
  EXPECT_EQ(summary->indexed, 6);
  EXPECT_EQ(summary->without_roles, 1);
  auto after = archive_->load_search_features(std::nullopt);
  ASSERT_TRUE(after);
  ASSERT_EQ(before->size(), after->size());
  for (std::size_t i = 0; i < before->size(); ++i) {
    EXPECT_TRUE((*before)[i].present);
    EXPECT_EQ((*before)[i].features, (*after)[i].features) << (*before)[i].name;
    EXPECT_EQ((*before)[i].problem, (*after)[i].problem);
  }
  auto verified = verify_archive(*archive_);
  ASSERT_TRUE(verified);
  EXPECT_TRUE(verified->problems.empty())
      << verified->problems.front().where << ": " << verified->problems.front().what;
}

TEST_F(SearchArchive, AClipWithoutRolesIsLeftOutWithTheReason) {
  auto result = search_archive(*archive_, like("walk"));
  ASSERT_TRUE(result);
  ASSERT_EQ(result->left_out.size(), 1u);
  EXPECT_EQ(result->left_out[0].name, "sinusoidal");
  EXPECT_NE(result->left_out[0].reason.find("no body roles"), std::string::npos);
}

TEST_F(SearchArchive, BadQueriesSayWhatIsWrong) {
  auto unknown = search_archive(*archive_, like("no_such_clip"));
  ASSERT_FALSE(unknown);
  EXPECT_EQ(unknown.error().code, ErrorCode::kNotFound);

  SearchRequest past_end = like("wave");
  past_end.frames = "100:400";
  auto range = search_archive(*archive_, past_end);
  ASSERT_FALSE(range);
  EXPECT_EQ(range.error().code, ErrorCode::kUsage);
  EXPECT_NE(range.error().message.find("the clip has 150 frames"), std::string::npos)
      << range.error().message;

  auto no_roles = search_archive(*archive_, like("sinusoidal"));
  ASSERT_FALSE(no_roles);
  EXPECT_EQ(no_roles.error().code, ErrorCode::kUsage);
  EXPECT_NE(no_roles.error().message.find("no body roles"), std::string::npos);

  SearchRequest zero = like("wave");
  zero.top = 0;
  auto none = search_archive(*archive_, zero);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, ErrorCode::kUsage);
  EXPECT_NE(none.error().message.find("--top must be at least 1"), std::string::npos);
}

TEST_F(SearchArchive, AFileOutsideTheArchiveIsAQueryToo) {
  const auto s = test::synthetic_humanoid();
  const std::string path = (*dir_ / "query.bvh").string();
  test::write_text(path, io::write_bvh(s, test::moved(test::synthetic_wave(s, 5), 30, {5, 0, 5})));
  SearchRequest r;
  r.like_file = path;
  auto result = search_archive(*archive_, r);
  ASSERT_TRUE(result) << result.error().message;
  ASSERT_GE(result->hits.size(), 2u);
  // The wave and its moved copy, in either order, before anything else.
  EXPECT_EQ(result->hits[0].name.rfind("wave", 0), 0u);
  EXPECT_LT(rank_of(*result, "wave"), rank_of(*result, "wave_mirrored"));
  EXPECT_LT(rank_of(*result, "wave_moved"), rank_of(*result, "wave_mirrored"));
}

// A server's corpus is loaded once and again only when the archive's clips change: an insert or
// a removal is seen by the next search, and an unchanged archive costs no load.
TEST(SearchCorpusCache, LoadsAgainOnlyWhenTheClipsChange) {
  test::TempDir dir;
  const auto s = test::synthetic_humanoid();
  const motion::Clip walk = test::synthetic_walk(s, 3);
  test::write_text(dir / "walk.bvh", io::write_bvh(s, walk));
  test::write_text(dir / "walk_moved.bvh", io::write_bvh(s, test::moved(walk, 40, {90, 0, 20})));
  test::write_text(dir / "wave.bvh", io::write_bvh(s, test::synthetic_wave(s, 3)));
  auto archive = store::Archive::open((dir / "a.db").string());
  ASSERT_TRUE(archive);
  IngestOptions options;
  options.codec = "reference";
  options.jobs = 1;
  ASSERT_EQ(
      ingest(**archive, {(dir / "walk.bvh").string(), (dir / "walk_moved.bvh").string()}, options)
          .archived,
      2);

  SearchCorpusCache cache;
  auto first = cache.get(**archive);
  ASSERT_TRUE(first) << first.error().message;
  auto again = cache.get(**archive);
  ASSERT_TRUE(again);
  EXPECT_EQ(first->get(), again->get());
  EXPECT_EQ(cache.loads(), 1);
  SearchRequest request;
  request.like = "walk";
  auto found = search_corpus(**again, **archive, request);
  ASSERT_TRUE(found) << found.error().message;
  ASSERT_EQ(found->hits.size(), 1u);
  EXPECT_EQ(found->hits[0].name, "walk_moved");

  // Another connection adds a clip: the next get sees it.
  auto writer = store::Archive::open((dir / "a.db").string());
  ASSERT_TRUE(writer);
  ASSERT_EQ(ingest(**writer, {(dir / "wave.bvh").string()}, options).archived, 1);
  auto grown = cache.get(**archive);
  ASSERT_TRUE(grown);
  EXPECT_EQ(cache.loads(), 2);
  EXPECT_EQ((*grown)->index.clips().size(), 3u);
  found = search_corpus(**grown, **archive, request);
  ASSERT_TRUE(found);
  EXPECT_EQ(found->hits.size(), 2u);

  ASSERT_TRUE((*writer)->remove_clip((*grown)->index.clips()[1].clip_id));
  auto shrunk = cache.get(**archive);
  ASSERT_TRUE(shrunk);
  EXPECT_EQ(cache.loads(), 3);
  EXPECT_EQ((*shrunk)->index.clips().size(), 2u);

  // Past its age the corpus is loaded again even when the clips are the same (a reindex).
  SearchCorpusCache ageless(0.0);
  ASSERT_TRUE(ageless.get(**archive));
  ASSERT_TRUE(ageless.get(**archive));
  EXPECT_EQ(ageless.loads(), 2);
}

TEST(SearchFeatures, RemovingAClipRemovesItsFeatures) {
  test::TempDir dir;
  const auto s = test::synthetic_humanoid();
  test::write_text(dir / "walk.bvh", io::write_bvh(s, test::synthetic_walk(s, 2)));
  auto archive = store::Archive::open(":memory:");
  ASSERT_TRUE(archive);
  IngestOptions options;
  options.codec = "reference";
  options.jobs = 1;
  ASSERT_EQ(ingest(**archive, {(dir / "walk.bvh").string()}, options).archived, 1);
  auto rows = (*archive)->load_search_features(std::nullopt);
  ASSERT_TRUE(rows);
  ASSERT_EQ(rows->size(), 1u);
  EXPECT_EQ((*rows)[0].samples, search::sample_count(60, 1.0 / 30));
  auto report = (*archive)->report();
  ASSERT_TRUE(report);
  const auto search_stream =
      std::find_if(report->streams.begin(), report->streams.end(),
                   [](const store::StreamUsage& u) { return u.stream == "search"; });
  ASSERT_NE(search_stream, report->streams.end());
  EXPECT_EQ(search_stream->bytes, static_cast<std::int64_t>((*rows)[0].features.size()));
  ASSERT_TRUE((*archive)->remove_clip((*rows)[0].clip_id));
  rows = (*archive)->load_search_features(std::nullopt);
  ASSERT_TRUE(rows);
  EXPECT_TRUE(rows->empty());
  report = (*archive)->report();
  ASSERT_TRUE(report);
  for (const auto& u : report->streams) EXPECT_NE(u.stream, "search");
}

}  // namespace
}  // namespace mocarc::service
