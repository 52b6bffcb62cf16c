#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli_run.h"
#include "command.h"
#include "io/bvh_writer.h"
#include "support/synthetic_motion.h"
#include "support/test_support.h"

namespace mocarc::cli {
namespace {

// One archive for the suite: a synthetic wave, its moved copy, a walk, and a skeleton without
// body roles.
class SearchCommand : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    const auto s = test::synthetic_humanoid();
    const motion::Clip wave = test::synthetic_wave(s, 4);
    std::filesystem::create_directories(*dir_ / "src");
    test::write_text(*dir_ / "src" / "wave.bvh", io::write_bvh(s, wave));
    test::write_text(*dir_ / "src" / "wave_moved.bvh",
                     io::write_bvh(s, test::moved(wave, 90, {100, 0, 100})));
    test::write_text(*dir_ / "src" / "walk.bvh", io::write_bvh(s, test::synthetic_walk(s, 4)));
    std::filesystem::copy_file(test::data_file("fixtures/sinusoidal.bvh"),
                               *dir_ / "src" / "sinusoidal.bvh");
    db_ = (*dir_ / "a.db").string();
    const CliRun run = mocarc(
        {"ingest", "--db", db_, "--codec", "reference", "--jobs", "1", (*dir_ / "src").string()});
    ASSERT_EQ(run.status, kExitOk) << run.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static test::TempDir* dir_;
  static std::string db_;
};
test::TempDir* SearchCommand::dir_ = nullptr;
std::string SearchCommand::db_;

TEST_F(SearchCommand, PrintsTheBestMatchesAsJson) {
  const CliRun run = mocarc({"search", "--db", db_, "--like", "wave", "--top", "2", "--json"});
  ASSERT_EQ(run.status, kExitOk) << run.err;
  const auto doc = nlohmann::json::parse(run.out);
  ASSERT_EQ(doc["matches"].size(), 2u);
  EXPECT_EQ(doc["matches"][0]["name"], "wave_moved");
  EXPECT_EQ(doc["matches"][0]["rank"], 1);
  EXPECT_EQ(doc["query"]["name"], "default/wave");
  EXPECT_FALSE(doc.contains("left_out"));  // only with --explain
}

TEST_F(SearchCommand, ExplainListsTheClipsLeftOut) {
  const CliRun run =
      mocarc({"search", "--db", db_, "--like", "walk", "--frames", "30:60", "--explain"});
  ASSERT_EQ(run.status, kExitOk) << run.err;
  EXPECT_NE(run.out.find("left out: default/sinusoidal"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("no body roles"), std::string::npos);
  EXPECT_NE(run.out.find("(a range)"), std::string::npos);
}

TEST_F(SearchCommand, BadQueriesGetTheirExitStatus) {
  CliRun run = mocarc({"search", "--db", db_, "--like", "nothing"});
  EXPECT_EQ(run.status, kExitNotFound) << run.err;
  run = mocarc({"search", "--db", db_, "--like", "wave", "--frames", "0:1000"});
  EXPECT_EQ(run.status, kExitUsage) << run.err;
  EXPECT_NE(run.err.find("the clip has 120 frames"), std::string::npos) << run.err;
  run = mocarc({"search", "--db", db_, "--like", "sinusoidal"});
  EXPECT_EQ(run.status, kExitUsage) << run.err;
  EXPECT_NE(run.err.find("no body roles"), std::string::npos) << run.err;
  run = mocarc({"search", "--db", db_, "--like", "wave", "--top", "0"});
  EXPECT_EQ(run.status, kExitUsage) << run.err;
  run = mocarc({"search", "--db", db_});
  EXPECT_EQ(run.status, kExitUsage) << run.err;
}

TEST_F(SearchCommand, ReindexWithAMappingFileGivesRolesToASkeletonWithout) {
  const auto roles = *dir_ / "roles.txt";
  test::write_text(roles,
                   "root = base\nhead = child3\nleft_hand = child1\nright_hand = child2\n"
                   "left_foot = child1\nright_foot = child2\n");
  CliRun run = mocarc({"reindex", "--db", db_, "--roles", roles.string()});
  EXPECT_EQ(run.status, kExitOk) << run.err;
  EXPECT_NE(run.out.find("4 of 4 clips indexed"), std::string::npos) << run.out;
  run = mocarc({"verify", "--db", db_});
  EXPECT_EQ(run.status, kExitOk) << run.err;
  run = mocarc({"reindex", "--db", db_});  // back to the table: sinusoidal has no roles again
  EXPECT_NE(run.out.find("3 of 4 clips indexed, 1 without body roles"), std::string::npos)
      << run.out;
}

}  // namespace
}  // namespace mocarc::cli
