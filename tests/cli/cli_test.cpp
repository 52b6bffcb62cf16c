// The command line end to end, in-process (messages and exit statuses) and as a child process
// (a kill during ingest).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app.h"
#include "cli/cli_run.h"
#include "io/bvh_reader.h"
#include "motion/metrics.h"
#include "store/archive.h"
#include "support/test_support.h"

namespace mocarc::cli {
namespace {

namespace fs = std::filesystem;

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(dir / "src" / "cmu");
    fs::copy_file(test::data_file("02_01.bvh"), dir / "src" / "cmu" / "02_01.bvh");
    fs::copy_file(test::data_file("dataset-1_dash_normal_001.bvh"), dir / "src" / "dash.bvh");
    fs::copy_file(test::data_file("fixtures/mixamo_colon_names.bvh"), dir / "src" / "mixamo.bvh");
    db = (dir / "a.db").string();
  }
  CliRun ingest(std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"ingest", "--db", db};
    args.insert(args.end(), extra.begin(), extra.end());
    args.push_back((dir / "src").string());
    return mocarc(args);
  }
  test::TempDir dir;
  std::string db;
};

TEST_F(CliTest, IngestListExtractReportVerify) {
  const CliRun in = ingest({"--tolerance", "0.01"});
  ASSERT_EQ(in.status, 0) << in.err;
  EXPECT_NE(in.out.find("3 archived"), std::string::npos) << in.out;

  const CliRun ls = mocarc({"ls", "--db", db, "--json"});
  ASSERT_EQ(ls.status, 0) << ls.err;
  const auto clips = nlohmann::json::parse(ls.out);
  ASSERT_EQ(clips.size(), 3u);
  std::set<std::string> names;
  for (const auto& c : clips) {
    names.insert(c["name"].get<std::string>());
    for (const char* key :
         {"id", "collection", "frames", "fps", "joints", "raw_f32_bytes", "stored_bytes"}) {
      EXPECT_TRUE(c.contains(key)) << key;
    }
    EXPECT_GT(c["stored_bytes"].get<std::int64_t>(), 0);
    EXPECT_LT(c["stored_bytes"].get<std::int64_t>(), c["raw_f32_bytes"].get<std::int64_t>());
    EXPECT_LE(c["max_err"].get<double>(), 0.01);
    EXPECT_EQ(c["codec"], "pga");
    EXPECT_EQ(c["codec_variant"].get<std::string>().rfind("k=", 0), 0u) << c["codec_variant"];
  }
  EXPECT_EQ(names, (std::set<std::string>{"cmu/02_01", "dash", "mixamo"}));

  const CliRun csv =
      mocarc({"extract", "--db", db, "cmu/02_01", "--frames", "10:20", "--format", "csv"});
  ASSERT_EQ(csv.status, 0) << csv.err;
  std::istringstream lines(csv.out);
  std::string header, first;
  std::getline(lines, header);
  std::getline(lines, first);
  EXPECT_EQ(header.rfind("frame,Hips.Xposition,Hips.Yposition", 0), 0u) << header;
  EXPECT_EQ(first.rfind("10,", 0), 0u);
  EXPECT_EQ(std::count(csv.out.begin(), csv.out.end(), '\n'), 11);

  const CliRun js = mocarc({"extract", "--db", db, "dash", "--frames", "5:", "--format", "json"});
  ASSERT_EQ(js.status, 0) << js.err;
  const auto doc = nlohmann::json::parse(js.out);
  EXPECT_EQ(doc["first_frame"], 5);
  EXPECT_EQ(doc["frames"].size(), 15u);
  EXPECT_EQ(doc["frames"][0]["index"], 5);
  EXPECT_EQ(doc["skeleton"]["joints"].size(), 22u);

  const CliRun report = mocarc({"report", "--db", db, "--json"});
  ASSERT_EQ(report.status, 0) << report.err;
  const auto r = nlohmann::json::parse(report.out);
  for (const char* key :
       {"clips", "frames", "raw_f32_bytes", "stored_bytes", "db_file_bytes", "ratio"}) {
    EXPECT_TRUE(r.contains(key)) << key;
  }
  EXPECT_EQ(r["clips"], 3);
  std::int64_t sum = 0;
  for (const auto& c : clips) sum += c["stored_bytes"].get<std::int64_t>();
  EXPECT_EQ(r["stored_bytes"].get<std::int64_t>(), sum);
  EXPECT_GE(r["db_file_bytes"].get<std::int64_t>(), r["stored_bytes"].get<std::int64_t>());
  std::int64_t variant_clips = 0;
  for (const auto& v : r["by_codec_variant"]) variant_clips += v["clips"].get<std::int64_t>();
  EXPECT_EQ(variant_clips, 3);

  const CliRun verify = mocarc({"verify", "--db", db});
  EXPECT_EQ(verify.status, 0) << verify.err;
}

TEST_F(CliTest, FullExtractReproducesTheSourceWithinTolerance) {
  ASSERT_EQ(ingest({"--tolerance", "0.01"}).status, 0);
  for (const std::string name : {"cmu/02_01", "dash", "mixamo"}) {
    const fs::path out = dir / "out.bvh";
    const CliRun ex = mocarc({"extract", "--db", db, name, "-o", out.string()});
    ASSERT_EQ(ex.status, 0) << ex.err;
    const std::string source = (dir / "src" / (name + ".bvh")).string();
    auto original = io::read_bvh_file(source);
    auto extracted = io::read_bvh_file(out.string());
    ASSERT_TRUE(original.ok() && extracted.ok());
    EXPECT_TRUE(original->skeleton == extracted->skeleton) << name;
    EXPECT_EQ(original->clip.frame_count, extracted->clip.frame_count);
    EXPECT_EQ(original->clip.frame_time_s, extracted->clip.frame_time_s);
    const auto e = motion::measure_error(original->skeleton, original->clip, extracted->clip);
    EXPECT_LE(e.max_err, 0.01) << name << " frame " << e.worst_frame;
  }
}

// -o onto a device node writes the device and leaves the node (it once became a regular file);
// a directory and a missing folder are refused before anything is written.
TEST_F(CliTest, ExtractOutputKeepsDevicesAndRefusesDirectories) {
  ASSERT_EQ(ingest().status, 0);
  const std::string device = (dir / "null").string();
  if (::mknod(device.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0) {
    std::cerr << "[ SKIPPED  ] the device-node part: mknod is not allowed here\n";
  } else if (std::ofstream(device)) {
    const CliRun ex = mocarc({"extract", "--db", db, "dash", "--format", "csv", "-o", device});
    EXPECT_EQ(ex.status, 0) << ex.err;
    EXPECT_TRUE(fs::is_character_file(device));
  }
  const CliRun folder = mocarc({"extract", "--db", db, "dash", "-o", dir.path().string()});
  EXPECT_EQ(folder.status, 2);
  EXPECT_NE(folder.err.find(dir.path().string() + ": is a directory"), std::string::npos)
      << folder.err;
  const std::string missing = (dir / "no" / "out.bvh").string();
  const CliRun nowhere = mocarc({"extract", "--db", db, "dash", "-o", missing});
  EXPECT_EQ(nowhere.status, 3);
  EXPECT_NE(nowhere.err.find(missing + ": folder " + (dir / "no").string() + " does not exist"),
            std::string::npos)
      << nowhere.err;
  // Through a symlink: the link stays, its target gets the clip.
  test::write_text(dir / "target.bvh", "old");
  fs::create_symlink("target.bvh", dir / "link.bvh");
  ASSERT_EQ(mocarc({"extract", "--db", db, "dash", "-o", (dir / "link.bvh").string()}).status, 0);
  EXPECT_TRUE(fs::is_symlink(dir / "link.bvh"));
  EXPECT_EQ(test::read_text(dir / "target.bvh"), mocarc({"extract", "--db", db, "dash"}).out);
}

TEST_F(CliTest, ExitStatusesAndMessages) {
  ASSERT_EQ(ingest().status, 0);
  const CliRun unknown = mocarc({"extract", "--db", db, "no/such/clip"});
  EXPECT_EQ(unknown.status, 3);
  EXPECT_NE(unknown.err.find("mocarc: "), std::string::npos);
  EXPECT_NE(unknown.err.find("no/such/clip"), std::string::npos) << unknown.err;

  EXPECT_EQ(mocarc({"extract", "--db", db, "dash", "--frames", "9:3"}).status, 2);
  EXPECT_EQ(mocarc({"extract", "--db", db, "dash", "--frames", "0:21"}).status, 2);
  EXPECT_EQ(mocarc({"extract", "--db", db, "dash", "--frames", "x"}).status, 2);
  const CliRun format = mocarc({"extract", "--db", db, "dash", "--format", "fbx"});
  EXPECT_EQ(format.status, 2);
  EXPECT_NE(format.err.find("unknown format 'fbx'"), std::string::npos);
  EXPECT_EQ(mocarc({"frobnicate"}).status, 2);
  EXPECT_EQ(mocarc({"ingest", "--db", db, "--tolerance", "-1", (dir / "src").string()}).status, 2);
  EXPECT_EQ(mocarc({"ingest", "--db", db, "--units", "parsec", (dir / "src").string()}).status, 2);
  EXPECT_EQ(mocarc({"rm", "--db", db, "nothing"}).status, 3);

  const CliRun rm = mocarc({"rm", "--db", db, "dash"});
  EXPECT_EQ(rm.status, 0) << rm.err;
  EXPECT_EQ(mocarc({"extract", "--db", db, "dash"}).status, 3);
}

TEST_F(CliTest, MalformedFilesAreNamedAndTheRestArchived) {
  test::write_text(
      dir / "src" / "bad_count.bvh",
      "HIERARCHY\nROOT a\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xrotation Yrotation\n}\nMOTION\n"
      "Frames: 1\nFrame Time: 0.1\n1 2 3\n");
  test::write_text(dir / "src" / "empty.bvh", "");
  const CliRun in = ingest();
  EXPECT_EQ(in.status, 1);
  EXPECT_NE(in.out.find("3 archived"), std::string::npos) << in.out;
  EXPECT_NE(in.err.find("bad_count.bvh:5:"), std::string::npos) << in.err;
  EXPECT_NE(in.err.find("empty.bvh"), std::string::npos) << in.err;
  EXPECT_EQ(mocarc({"verify", "--db", db}).status, 0);
}

TEST_F(CliTest, ReingestIsANoOpAndChangesNeedReplace) {
  ASSERT_EQ(ingest().status, 0);
  const CliRun again = ingest();
  EXPECT_EQ(again.status, 0);
  EXPECT_NE(again.out.find("0 archived"), std::string::npos) << again.out;
  EXPECT_NE(again.out.find("3 unchanged"), std::string::npos) << again.out;

  // A changed file under the same name: an error without --replace, archived with it.
  std::string text = test::read_text(dir / "src" / "dash.bvh");
  text += "\n";
  test::write_text(dir / "src" / "dash.bvh", text);
  const CliRun conflict = ingest();
  EXPECT_EQ(conflict.status, 1);
  EXPECT_NE(conflict.err.find("--replace"), std::string::npos) << conflict.err;
  const CliRun replaced = ingest({"--replace"});
  EXPECT_EQ(replaced.status, 0) << replaced.err;
  EXPECT_NE(replaced.out.find("1 archived"), std::string::npos) << replaced.out;
  const auto clips = nlohmann::json::parse(mocarc({"ls", "--db", db, "--json"}).out);
  EXPECT_EQ(clips.size(), 3u);
}

TEST_F(CliTest, TwoSourcesWithOneNameInOneIngest) {
  fs::create_directories(dir / "other");
  fs::copy_file(test::data_file("dataset-1_walk_normal_002.bvh"), dir / "other" / "dash.bvh");
  const CliRun in = mocarc({"ingest", "--db", db, (dir / "src" / "dash.bvh").string(),
                            (dir / "other" / "dash.bvh").string()});
  EXPECT_EQ(in.status, 1);
  EXPECT_NE(in.err.find("clip name 'dash' is also that of"), std::string::npos) << in.err;
  const auto clips = nlohmann::json::parse(mocarc({"ls", "--db", db, "--json"}).out);
  ASSERT_EQ(clips.size(), 1u);
  EXPECT_EQ(clips[0]["frames"], 20);  // the first source, not the second (31 frames)
}

TEST_F(CliTest, VerifyFindsACorruptBlock) {
  ASSERT_EQ(ingest().status, 0);
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &raw), SQLITE_OK);
  // The last byte of the first clip's body: the payload of its last block.
  ASSERT_EQ(sqlite3_exec(raw,
                         "UPDATE clips SET body = CAST(substr(body, 1, length(body) - 1) "
                         "|| x'00' AS BLOB)"
                         " WHERE id = (SELECT min(id) FROM clips)",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(raw);
  const CliRun verify = mocarc({"verify", "--db", db});
  EXPECT_EQ(verify.status, 4) << verify.out << verify.err;
  EXPECT_NE(verify.err.find("block"), std::string::npos) << verify.err;
}

TEST_F(CliTest, ReadingCommandsDoNotCreateAnArchive) {
  const std::string missing = (dir / "typo.db").string();
  for (std::vector<std::string> args : {std::vector<std::string>{"ls", "--db", missing},
                                        {"report", "--db", missing},
                                        {"verify", "--db", missing},
                                        {"extract", "--db", missing, "x"},
                                        {"rm", "--db", missing, "x"}}) {
    const CliRun r = mocarc(args);
    EXPECT_EQ(r.status, 3) << args[0];
    EXPECT_NE(r.err.find("no such archive"), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(missing));
}

TEST_F(CliTest, ForeignFileIsRefused) {
  test::write_text(dir / "not.db",
                   "this is not a database, just text that goes on for a while......");
  const CliRun ls = mocarc({"ls", "--db", (dir / "not.db").string()});
  EXPECT_EQ(ls.status, 4);
  EXPECT_NE(ls.err.find("not.db"), std::string::npos) << ls.err;
}

// A kill -9 at any moment of an ingest leaves only complete clips, and a second ingest finishes.
TEST(CliKill, KillDuringIngestLeavesTheArchiveConsistent) {
  test::TempDir dir;
  const fs::path src = dir / "src";
  fs::create_directories(src);
  // Many small copies: each is its own clip and its own transaction.
  for (int i = 0; i < 40; ++i) {
    fs::copy_file(test::data_file("dataset-1_walk_normal_002.bvh"),
                  src / ("walk_" + std::to_string(i) + ".bvh"));
    fs::copy_file(test::data_file("02_01.bvh"), src / ("cmu_" + std::to_string(i) + ".bvh"));
  }
  const std::string db = (dir / "k.db").string();
  for (int delay_ms : {150, 400}) {
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const int null_fd = open("/dev/null", O_WRONLY);
      dup2(null_fd, 1);
      dup2(null_fd, 2);
      execl(test::mocarc_binary().c_str(), "mocarc", "ingest", "--db", db.c_str(), "--jobs", "1",
            "--claim-lease", "1", src.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    usleep(delay_ms * 1000);
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status))
        << "the ingest finished before the kill; the test needs more files";
    auto archive = store::Archive::open(db);
    if (!archive) continue;  // killed before the file was created
    auto clips = (*archive)->list_clips(std::nullopt);
    ASSERT_TRUE(clips.ok()) << clips.error().message;
    const CliRun verify = mocarc({"verify", "--db", db});
    EXPECT_EQ(verify.status, 0) << verify.out << verify.err;
  }
  // The killed ingests' claims (held to the second) have expired 2.2 s on.
  usleep(2200 * 1000);
  const CliRun finish = mocarc({"ingest", "--db", db, src.string()});
  EXPECT_EQ(finish.status, 0) << finish.err;
  const auto clips = nlohmann::json::parse(mocarc({"ls", "--db", db, "--json"}).out);
  EXPECT_EQ(clips.size(), 80u);
  EXPECT_EQ(mocarc({"verify", "--db", db}).status, 0);
}

}  // namespace
}  // namespace mocarc::cli
