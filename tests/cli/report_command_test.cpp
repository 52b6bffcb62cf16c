// mocarc report: the table, --json (every key of the contract and the accounting added for
// collections), --csv (section,item,key,value), --top and --clip.
#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "app.h"
#include "cli/cli_run.h"
#include "support/test_support.h"

namespace mocarc::cli {
namespace {

namespace fs = std::filesystem;

// RFC 4180 rows: quoted fields may hold commas, doubled quotes and line breaks.
std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows(1);
  std::string field;
  bool quoted = false, row_open = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    if (quoted) {
      if (ch == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (ch == '"') {
        quoted = false;
      } else {
        field += ch;
      }
      continue;
    }
    row_open = true;
    if (ch == '"') {
      quoted = true;
    } else if (ch == ',') {
      rows.back().push_back(std::move(field));
      field.clear();
    } else if (ch == '\n') {
      rows.back().push_back(std::move(field));
      field.clear();
      rows.emplace_back();
      row_open = false;
    } else {
      field += ch;
    }
  }
  if (row_open) rows.back().push_back(std::move(field));
  if (rows.back().empty()) rows.pop_back();
  return rows;
}

std::int64_t sum_of(const nlohmann::json& array, const char* key) {
  std::int64_t sum = 0;
  for (const auto& item : array) sum += item[key].get<std::int64_t>();
  return sum;
}

class ReportCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(dir / "src" / "cmu");
    fs::copy_file(test::data_file("02_01.bvh"), dir / "src" / "cmu" / "02_01.bvh");
    fs::copy_file(test::data_file("dataset-1_dash_normal_001.bvh"), dir / "src" / "dash.bvh");
    fs::copy_file(test::data_file("dataset-1_walk_normal_002.bvh"), dir / "src" / "walk.bvh");
    // A name a CSV must quote.
    fs::copy_file(test::data_file("fixtures/mixamo_colon_names.bvh"),
                  dir / "src" / "odd, \"quoted\" name.bvh");
    db = (dir / "r.db").string();
    const CliRun in = mocarc({"ingest", "--db", db, "--tolerance", "0.01", (dir / "src").string()});
    ASSERT_EQ(in.status, 0) << in.err;
    // A second collection, so that the breakdowns have more than one row.
    const CliRun more = mocarc({"ingest", "--db", db, "--collection", "extra", "--tolerance",
                                "0.01", test::data_file("dataset-1_walk_normal_002.bvh").string()});
    ASSERT_EQ(more.status, 0) << more.err;
  }
  nlohmann::json report_json(std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"report", "--db", db, "--json"};
    args.insert(args.end(), extra.begin(), extra.end());
    const CliRun r = mocarc(args);
    EXPECT_EQ(r.status, 0) << r.err;
    return r.status == 0 ? nlohmann::json::parse(r.out) : nlohmann::json::object();
  }
  test::TempDir dir;
  std::string db;
};

TEST_F(ReportCommand, JsonKeepsTheContractKeysAndItsPartsAddUp) {
  const nlohmann::json r = report_json();
  for (const char* key :
       {"clips",         "frames",           "duration_s",       "raw_f32_bytes",
        "source_bytes",  "stored_bytes",     "db_file_bytes",    "sqlite_overhead_bytes",
        "ratio",         "ratio_vs_source",  "bytes_per_second", "by_stream",
        "by_collection", "by_codec_variant", "model_bytes",      "by_skeleton",
        "top_clips",     "worst_clips",      "model_sharing",    "errors",
        "sqlite"}) {
    EXPECT_TRUE(r.contains(key)) << key;
  }
  EXPECT_FALSE(r.contains("clip"));
  ASSERT_EQ(r["clips"], 5);
  const auto stored = r["stored_bytes"].get<std::int64_t>();
  const auto file = r["db_file_bytes"].get<std::int64_t>();
  EXPECT_EQ(file, static_cast<std::int64_t>(fs::file_size(db)));

  // Every stream kind, SQLite's overhead included, adds up to the file.
  std::int64_t by_stream = 0;
  for (const auto& [kind, usage] : r["by_stream"].items())
    by_stream += usage["bytes"].get<std::int64_t>();
  EXPECT_EQ(by_stream, file);
  // PGA blocks (one blob per block) are reported by the streams they hold.
  EXPECT_FALSE(r["by_stream"].contains("pga"));
  EXPECT_TRUE(r["by_stream"].contains("root"));
  EXPECT_TRUE(r["by_stream"].contains("residuals"));
  // The clips' stored bytes are every stream but SQLite's pages and the search features, which
  // are counted apart (docs/search.md).
  ASSERT_TRUE(r["by_stream"].contains("search"));
  EXPECT_EQ(by_stream - r["by_stream"]["sqlite"]["bytes"].get<std::int64_t>() -
                r["by_stream"]["search"]["bytes"].get<std::int64_t>(),
            stored);
  EXPECT_EQ(r["by_stream"]["models"]["bytes"], r["model_bytes"]);
  EXPECT_EQ(sum_of(r["by_collection"], "stored_bytes"), stored);
  EXPECT_EQ(sum_of(r["by_collection"], "clips"), 5);
  EXPECT_EQ(sum_of(r["by_skeleton"], "stored_bytes"), stored);
  EXPECT_EQ(sum_of(r["by_skeleton"], "frames"), r["frames"].get<std::int64_t>());

  // Every clip is in the top list (5 < the default 10), largest first.
  const CliRun ls = mocarc({"ls", "--db", db, "--json"});
  const auto clips = nlohmann::json::parse(ls.out);
  ASSERT_EQ(r["top_clips"].size(), clips.size());
  for (std::size_t i = 1; i < r["top_clips"].size(); ++i) {
    EXPECT_GE(r["top_clips"][i - 1]["stored_bytes"], r["top_clips"][i]["stored_bytes"]);
  }
  const auto& worst = r["worst_clips"];
  for (std::size_t i = 1; i < worst.size(); ++i) {
    EXPECT_GE(worst[i - 1]["target_use"].get<double>(), worst[i]["target_use"].get<double>());
  }
  EXPECT_DOUBLE_EQ(worst[0]["target_use"].get<double>(),
                   worst[0]["max_err"].get<double>() / worst[0]["error_target"].get<double>());
  EXPECT_EQ(r["errors"]["max_err"]["count"], 5);
  EXPECT_LE(r["errors"]["max_err"]["max"].get<double>(), 0.01);
  EXPECT_EQ(r["errors"]["targets"][0]["kind"], "tolerance");
  const auto& sharing = r["model_sharing"];
  EXPECT_EQ(sharing["model_bytes"], r["model_bytes"]);
  EXPECT_LE(sharing["clips_per_model"]["min"].get<std::int64_t>(),
            sharing["clips_per_model"]["max"].get<std::int64_t>());
  EXPECT_TRUE(r["sqlite"]["dbstat"].get<bool>());
  std::int64_t btree_bytes = 0;
  for (const auto& b : r["sqlite"]["btrees"]) btree_bytes += b["bytes"].get<std::int64_t>();
  EXPECT_EQ(btree_bytes + r["sqlite"]["freelist_pages"].get<std::int64_t>() *
                              r["sqlite"]["page_size"].get<std::int64_t>(),
            file);
}

TEST_F(ReportCommand, TopAndClipOptions) {
  const nlohmann::json top = report_json({"--top", "2"});
  ASSERT_EQ(top["top_clips"].size(), 2u);
  EXPECT_EQ(top["worst_clips"].size(), 2u);

  const nlohmann::json r = report_json({"--clip", "cmu/02_01"});
  ASSERT_TRUE(r.contains("clip"));
  const auto& clip = r["clip"];
  EXPECT_EQ(clip["name"], "cmu/02_01");
  // Its own rows and its shares make up its stored bytes.
  std::int64_t own = clip["header_bytes"].get<std::int64_t>() +
                     clip["metadata_bytes"].get<std::int64_t>() +
                     clip["shared_bytes"].get<std::int64_t>();
  own += sum_of(clip["streams"], "bytes");
  EXPECT_EQ(own, clip["stored_bytes"].get<std::int64_t>());
  // Segments cover the clip's frames in order; their models are listed.
  std::int64_t next = 0;
  for (const auto& s : clip["segments"]) {
    EXPECT_EQ(s["first_frame"].get<std::int64_t>(), next);
    next += s["frame_count"].get<std::int64_t>();
    if (!s["model_id"].is_null()) {
      bool listed = false;
      for (const auto& m : clip["models"]) listed = listed || m["id"] == s["model_id"];
      EXPECT_TRUE(listed) << s["model_id"];
    }
  }
  if (!clip["segments"].empty()) {
    EXPECT_EQ(next, clip["frames"].get<std::int64_t>());
  }

  // By id as well; an unknown clip is "not found"; --json and --csv exclude each other.
  const nlohmann::json by_id = report_json({"--clip", std::to_string(clip["id"].get<int>())});
  EXPECT_EQ(by_id["clip"]["name"], "cmu/02_01");
  const CliRun unknown = mocarc({"report", "--db", db, "--clip", "no/such"});
  EXPECT_EQ(unknown.status, 3);
  EXPECT_NE(unknown.err.find("no/such"), std::string::npos) << unknown.err;
  EXPECT_EQ(mocarc({"report", "--db", db, "--json", "--csv"}).status, 2);
  EXPECT_EQ(mocarc({"report", "--db", db, "--top", "-1"}).status, 2);
}

TEST_F(ReportCommand, CsvIsOneFigureARowThatReadsBack) {
  const CliRun run = mocarc({"report", "--db", db, "--csv", "--top", "1", "--clip", "dash"});
  ASSERT_EQ(run.status, 0) << run.err;
  const auto rows = parse_csv(run.out);
  ASSERT_GT(rows.size(), 10u);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"section", "item", "key", "value"}));
  std::map<std::string, std::string> total;
  std::int64_t stream_bytes = 0, top_rows = 0;
  std::set<std::string> sections, top_items;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const auto& row = rows[i];
    ASSERT_EQ(row.size(), 4u) << "row " << i;
    sections.insert(row[0]);
    if (row[0] == "total") total[row[2]] = row[3];
    if (row[0] == "stream" && row[2] == "bytes") stream_bytes += std::stoll(row[3]);
    if (row[0] == "top_clip" && row[2] == "rank") ++top_rows;
    if (row[0] == "top_clip" || row[0] == "worst_clip") top_items.insert(row[1]);
  }
  const nlohmann::json r = report_json();
  EXPECT_EQ(std::stoll(total["stored_bytes"]), r["stored_bytes"].get<std::int64_t>());
  EXPECT_EQ(std::stoll(total["db_file_bytes"]), r["db_file_bytes"].get<std::int64_t>());
  EXPECT_DOUBLE_EQ(std::stod(total["ratio"]), r["ratio"].get<double>());
  EXPECT_EQ(stream_bytes, r["db_file_bytes"].get<std::int64_t>());
  EXPECT_EQ(top_rows, 1);
  for (const char* section :
       {"total", "stream", "collection", "skeleton", "variant", "model_sharing", "errors",
        "error_target", "top_clip", "worst_clip", "sqlite", "btree", "clip", "clip_stream"}) {
    EXPECT_TRUE(sections.count(section)) << section;
  }

  // The clip with a comma and quotes in its name reads back whole (it is quoted in the CSV).
  const CliRun all = mocarc({"report", "--db", db, "--csv", "--top", "10"});
  ASSERT_EQ(all.status, 0);
  EXPECT_NE(all.out.find("\"default/odd, \"\"quoted\"\" name\""), std::string::npos);
  bool found = false;
  for (const auto& row : parse_csv(all.out)) {
    ASSERT_EQ(row.size(), 4u);
    found = found || (row[0] == "top_clip" && row[1] == "default/odd, \"quoted\" name");
  }
  EXPECT_TRUE(found);
}

TEST_F(ReportCommand, TheTableHasEverySection) {
  const CliRun r = mocarc({"report", "--db", db, "--top", "3", "--clip", "walk"});
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* heading :
       {"by stream kind", "sqlite overhead", "by collection:", "by skeleton:", "by codec variant:",
        "model sharing:", "error targets:", "top 3 clips by stored bytes:",
        "worst 3 clips by target use:", "sqlite: page size", "(default/walk)"}) {
    EXPECT_NE(r.out.find(heading), std::string::npos) << heading << "\n" << r.out;
  }
  // The contract's figures are in the table too.
  const nlohmann::json j = report_json();
  EXPECT_NE(r.out.find("stored " + std::to_string(j["stored_bytes"].get<std::int64_t>())),
            std::string::npos);
}

}  // namespace
}  // namespace mocarc::cli
