// mocarc ingest's summary: the line for people, --json for scripts, failures with their reasons.
#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app.h"
#include "cli/cli_run.h"
#include "support/test_support.h"

namespace mocarc::cli {
namespace {

namespace fs = std::filesystem;

class IngestCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(src);
    fs::copy_file(test::data_file("02_01.bvh"), src / "02_01.bvh");
    fs::copy_file(test::data_file("dataset-1_dash_normal_001.bvh"), src / "dash.bvh");
    fs::copy_file(test::data_file("dataset-1_walk_normal_002.bvh"), src / "walk.bvh");
    test::write_text(src / "broken.bvh", "HIERARCHY\nROOT a\n{\n\tOFFSET 0 0\n}\n");
  }
  CliRun ingest_json(std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"ingest", "--db", db, "--jobs", "2", "--json"};
    args.insert(args.end(), extra.begin(), extra.end());
    args.push_back(src.string());
    return mocarc(args);
  }
  test::TempDir dir;
  fs::path src = dir / "src";
  std::string db = (dir / "i.db").string();
};

TEST_F(IngestCommand, JsonSummaryCountsFramesFailuresAndRatio) {
  const CliRun in = ingest_json();
  EXPECT_EQ(in.status, 1) << in.err;  // one file failed
  const auto s = nlohmann::json::parse(in.out);
  EXPECT_EQ(s["clips"], 4);
  EXPECT_EQ(s["archived"], 3);
  EXPECT_EQ(s["replaced"], 0);
  EXPECT_EQ(s["unchanged"], 0);
  EXPECT_EQ(s["failed"], 1);
  ASSERT_EQ(s["failures"].size(), 1u);
  const auto& failure = s["failures"][0];
  EXPECT_EQ(failure["name"], "broken");
  EXPECT_NE(failure["reason"].get<std::string>().find("broken.bvh:4:"), std::string::npos)
      << failure["reason"];
  // The reason is on stderr too, and no progress bar is drawn off a terminal.
  EXPECT_NE(in.err.find("broken.bvh:4:"), std::string::npos) << in.err;
  EXPECT_EQ(in.err.find('\r'), std::string::npos);

  // Frames, bytes and ratio are those of the archived clips.
  const auto clips = nlohmann::json::parse(mocarc({"ls", "--db", db, "--json"}).out);
  ASSERT_EQ(clips.size(), 3u);
  std::int64_t frames = 0, raw = 0, stored = 0;
  for (const auto& c : clips) {
    frames += c["frames"].get<std::int64_t>();
    raw += c["raw_f32_bytes"].get<std::int64_t>();
    stored += c["stored_bytes"].get<std::int64_t>();
  }
  EXPECT_EQ(s["frames"], frames);
  EXPECT_EQ(s["raw_f32_bytes"], raw);
  // Stored bytes are each clip's as it was committed; later clips' shares of shared rows
  // (skeletons, models) change earlier ones', never the total by more than the shared rows.
  EXPECT_GT(s["stored_bytes"].get<std::int64_t>(), 0);
  EXPECT_DOUBLE_EQ(s["ratio"].get<double>(),
                   static_cast<double>(raw) / s["stored_bytes"].get<double>());
  EXPECT_GT(s["seconds"].get<double>(), 0.0);
  EXPECT_NEAR(s["frames_per_second"].get<double>(),
              static_cast<double>(frames) / s["seconds"].get<double>(), 1e-6);
  ASSERT_EQ(s["files"].size(), 4u);

  // Again: nothing to do but the broken file; a changed file with --replace is "replaced".
  const auto again = nlohmann::json::parse(ingest_json().out);
  EXPECT_EQ(again["unchanged"], 3);
  EXPECT_EQ(again["archived"], 0);
  EXPECT_EQ(again["failed"], 1);
  EXPECT_EQ(again["frames"], 0);
  test::write_text(src / "dash.bvh", test::read_text(src / "dash.bvh") + "\n");
  fs::remove(src / "broken.bvh");
  const CliRun replaced = ingest_json({"--replace"});
  EXPECT_EQ(replaced.status, 0) << replaced.err;
  const auto r = nlohmann::json::parse(replaced.out);
  EXPECT_EQ(r["archived"], 1);
  EXPECT_EQ(r["replaced"], 1);
  EXPECT_EQ(r["unchanged"], 2);
  EXPECT_TRUE(r["failures"].empty());
}

TEST_F(IngestCommand, TextSummaryNamesReplacedClips) {
  fs::remove(src / "broken.bvh");
  ASSERT_EQ(mocarc({"ingest", "--db", db, src.string()}).status, 0);
  test::write_text(src / "walk.bvh", test::read_text(src / "walk.bvh") + "\n");
  const CliRun in = mocarc({"ingest", "--db", db, "--replace", src.string()});
  EXPECT_EQ(in.status, 0) << in.err;
  EXPECT_NE(in.out.find("1 archived (1 replaced, 31 frames), 2 unchanged, 0 failed"),
            std::string::npos)
      << in.out;
}

// ACL's shell metric by default where the units are known; both targets together; ls and report
// show the metric each clip was held to and the error it reached on it.
TEST_F(IngestCommand, TheMetricHeldIsStoredAndShown) {
  const CliRun cmu = mocarc({"ingest", "--db", db, "--units", "cmu", "--tolerance", "1cm", "--json",
                             (src / "02_01.bvh").string()});
  ASSERT_EQ(cmu.status, 0) << cmu.err;
  const double cm = 2.54 / 0.45;
  const auto file = nlohmann::json::parse(cmu.out)["files"][0];
  EXPECT_NEAR(file["shell_distance"].get<double>() * cm, 3.0, 1e-9);
  EXPECT_LE(file["metric_max_err"].get<double>() * cm, 1.0);
  const CliRun both =
      mocarc({"ingest", "--db", db, "--collection", "both", "--units", "cm", "--target-distortion",
              "5", "--tolerance", "2cm", (src / "walk.bvh").string()});
  ASSERT_EQ(both.status, 0) << both.err;
  const CliRun joints =
      mocarc({"ingest", "--db", db, "--collection", "joints", "--units", "cm", "--tolerance", "1cm",
              "--shell-distance", "0", (src / "walk.bvh").string()});
  ASSERT_EQ(joints.status, 0) << joints.err;
  const CliRun ls = mocarc({"ls", "--db", db, "--json"});
  ASSERT_EQ(ls.status, 0) << ls.err;
  std::map<std::string, nlohmann::json> by_collection;
  for (const auto& c : nlohmann::json::parse(ls.out)) by_collection[c["collection"]] = c;
  ASSERT_EQ(by_collection.size(), 3u);
  EXPECT_EQ(by_collection["default"]["error_metric"], "shell 3cm");
  EXPECT_DOUBLE_EQ(by_collection["default"]["metric_max_err"].get<double>(),
                   file["metric_max_err"].get<double>());
  const auto& capped = by_collection["both"];
  EXPECT_EQ(capped["error_target_kind"], "distortion");
  EXPECT_EQ(capped["tolerance_cap"], 2.0);
  EXPECT_EQ(capped["error_metric"], "shell 3cm");
  EXPECT_LE(capped["metric_max_err"].get<double>(), 2.0);
  EXPECT_LE(capped["d"].get<double>(), 5.0);
  EXPECT_EQ(by_collection["joints"]["error_metric"], "joints");
  EXPECT_EQ(by_collection["joints"]["metric_max_err"], by_collection["joints"]["max_err"]);
  const CliRun text = mocarc({"ls", "--db", db});
  EXPECT_NE(text.out.find("shell 3cm"), std::string::npos) << text.out;
  const CliRun report = mocarc({"report", "--db", db, "--json"});
  ASSERT_EQ(report.status, 0) << report.err;
  const auto r = nlohmann::json::parse(report.out);
  EXPECT_EQ(r["errors"]["targets"].size(), 3u);
  EXPECT_EQ(r["errors"]["tolerance_use"]["count"], 3);
  EXPECT_EQ(r["errors"]["distortion_use"]["count"], 1);
  EXPECT_LE(r["errors"]["tolerance_use"]["max"].get<double>(), 1.0);
  // A shell with a unit and no --units takes each file's detected units; a file whose units
  // can't be found fails with why (ImplausibleSizeWarnsAndKeepsSourceUnits).
}

TEST_F(IngestCommand, UnitsAreDetectedPrintedAndStoredAsDetected) {
  fs::remove(src / "broken.bvh");
  // A CMU clip (CMU units) and two Bandai clips (centimetres): a unit-carrying tolerance works
  // without --units, each clip in its own detected unit.
  const CliRun in = mocarc({"ingest", "--db", db, "--tolerance", "1cm", src.string()});
  ASSERT_EQ(in.status, 0) << in.err;
  EXPECT_NE(in.out.find("; units cm (detected) 2 clips, cmu (detected) 1 clip"), std::string::npos)
      << in.out;
  const auto clips = nlohmann::json::parse(mocarc({"ls", "--db", db, "--json"}).out);
  ASSERT_EQ(clips.size(), 3u);
  for (const auto& c : clips) {
    EXPECT_EQ(c["units"], c["name"] == "02_01" ? "cmu" : "cm") << c["name"];
    EXPECT_EQ(c["units_detected"], true);
    // 1 cm in each clip's own units.
    EXPECT_NEAR(c["error_target"].get<double>(), c["name"] == "02_01" ? 0.45 / 2.54 : 1.0, 1e-12);
  }
}

TEST_F(IngestCommand, DeclaredUnitsAreStoredAsDeclared) {
  fs::remove(src / "broken.bvh");
  fs::remove(src / "02_01.bvh");
  const CliRun in = mocarc({"ingest", "--db", db, "--units", "mm", src.string()});
  ASSERT_EQ(in.status, 0) << in.err;
  EXPECT_NE(in.out.find("; units mm (declared)\n"), std::string::npos) << in.out;
  for (const auto& c : nlohmann::json::parse(mocarc({"ls", "--db", db, "--json"}).out)) {
    EXPECT_EQ(c["units"], "mm");
    EXPECT_EQ(c["units_detected"], false);
  }
}

TEST_F(IngestCommand, ImplausibleSizeWarnsAndKeepsSourceUnits) {
  const fs::path odd = dir / "odd";
  fs::create_directories(odd);
  fs::copy_file(test::data_file("fixtures/sinusoidal.bvh"), odd / "sinusoidal.bvh");
  const CliRun in = mocarc({"ingest", "--db", db, odd.string()});
  ASSERT_EQ(in.status, 0) << in.err;
  EXPECT_NE(in.err.find("mocarc: warning: " + (odd / "sinusoidal.bvh").string() +
                        ": the skeleton measures "),
            std::string::npos)
      << in.err;
  EXPECT_NE(in.err.find("source units"), std::string::npos) << in.err;
  EXPECT_NE(in.out.find("; units source units\n"), std::string::npos) << in.out;
  const auto clips = nlohmann::json::parse(mocarc({"ls", "--db", db, "--json"}).out);
  ASSERT_EQ(clips.size(), 1u);
  EXPECT_EQ(clips[0]["units"], "");
  EXPECT_EQ(clips[0]["units_detected"], false);
  // A tolerance with a unit then has nothing to be converted to: the file fails, with why.
  const CliRun cm =
      mocarc({"ingest", "--db", (dir / "j.db").string(), "--tolerance", "1cm", odd.string()});
  EXPECT_EQ(cm.status, 1);
  EXPECT_NE(cm.err.find("sinusoidal.bvh: tolerance 1cm has a unit"), std::string::npos) << cm.err;
}

}  // namespace
}  // namespace mocarc::cli
