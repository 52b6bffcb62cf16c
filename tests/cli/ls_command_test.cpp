// `mocarc ls` with the filters it shares with the server's /clips (service/clip_filter.h).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "app.h"
#include "cli/cli_run.h"
#include "support/test_support.h"

namespace mocarc::cli {
namespace {

namespace fs = std::filesystem;

class LsFilterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(dir / "src" / "cmu");
    fs::copy_file(test::data_file("02_01.bvh"), dir / "src" / "cmu" / "02_01.bvh");
    fs::copy_file(test::data_file("05_01.bvh"), dir / "src" / "cmu" / "05_01.bvh");
    fs::copy_file(test::data_file("dataset-1_dash_normal_001.bvh"), dir / "src" / "dash.bvh");
    db = (dir / "a.db").string();
    const CliRun in = mocarc({"ingest", "--db", db, (dir / "src").string()});
    ASSERT_EQ(in.status, 0) << in.err;
  }
  std::vector<std::string> names(std::vector<std::string> flags) {
    flags.insert(flags.begin(), {"ls", "--db", db, "--json"});
    const CliRun ls = mocarc(flags);
    EXPECT_EQ(ls.status, 0) << ls.err;
    std::vector<std::string> out;
    for (const auto& c : nlohmann::json::parse(ls.out)) out.push_back(c["name"]);
    return out;
  }
  test::TempDir dir;
  std::string db;
};

using Names = std::vector<std::string>;

TEST_F(LsFilterTest, FiltersNarrowTheList) {
  EXPECT_EQ(names({}), (Names{"cmu/02_01", "cmu/05_01", "dash"}));
  EXPECT_EQ(names({"--name", "cmu/*"}), (Names{"cmu/02_01", "cmu/05_01"}));
  EXPECT_EQ(names({"--name", "*5*"}), (Names{"cmu/05_01"}));
  EXPECT_EQ(names({"--min-frames", "344"}), (Names{"cmu/02_01", "cmu/05_01"}));
  EXPECT_EQ(names({"--max-frames", "344"}), (Names{"cmu/02_01", "dash"}));
  EXPECT_EQ(names({"--limit", "1", "--offset", "1"}), (Names{"cmu/05_01"}));
  EXPECT_EQ(names({"--collection", "default", "--name", "d*"}), (Names{"dash"}));
  const auto dash =
      nlohmann::json::parse(mocarc({"ls", "--db", db, "--json", "--name", "dash"}).out);
  ASSERT_EQ(dash.size(), 1u);
  const CliRun by_skeleton = mocarc({"ls", "--db", db, "--skeleton", "999"});
  EXPECT_EQ(by_skeleton.status, 0);
  // The table keeps its header line and shows only the matches.
  const CliRun table = mocarc({"ls", "--db", db, "--name", "cmu/*"});
  ASSERT_EQ(table.status, 0) << table.err;
  EXPECT_NE(table.out.find("cmu/05_01"), std::string::npos);
  EXPECT_EQ(table.out.find("dash"), std::string::npos);
  EXPECT_EQ(std::count(table.out.begin(), table.out.end(), '\n'), 3);
}

TEST_F(LsFilterTest, BadValuesAreUsageErrors) {
  const std::vector<std::string> bad[] = {
      {"--min-frames", "abc"}, {"--max-frames", "-2"}, {"--limit", "1.5"},
      {"--offset", "x"},       {"--skeleton", "one"},  {"--min-frames", "9", "--max-frames", "3"},
      {"--name", "[abc"}};
  for (const auto& flags : bad) {
    std::vector<std::string> args = {"ls", "--db", db};
    args.insert(args.end(), flags.begin(), flags.end());
    const CliRun ls = mocarc(args);
    EXPECT_EQ(ls.status, 2) << flags[0] << ": " << ls.err;
    EXPECT_NE(ls.err.find(flags[0]), std::string::npos) << ls.err;
    EXPECT_TRUE(ls.out.empty());
  }
  const CliRun unknown = mocarc({"ls", "--db", db, "--collection", "nosuch"});
  EXPECT_EQ(unknown.status, 3) << unknown.err;
}

}  // namespace
}  // namespace mocarc::cli
