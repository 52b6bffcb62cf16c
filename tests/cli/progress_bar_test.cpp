#include "progress_bar.h"

#include <gtest/gtest.h>

namespace mocarc::cli {
namespace {

service::IngestProgress progress(std::size_t done, std::size_t total, double seconds) {
  service::IngestProgress p;
  p.done = done;
  p.total = total;
  p.seconds = seconds;
  p.frames = static_cast<std::int64_t>(done) * 100;
  return p;
}

TEST(ProgressBar, EtaFollowsTheSourceBytesDone) {
  service::IngestProgress p = progress(1, 4, 10.0);
  // One clip of four, but a quarter of the bytes: the rest takes three times as long.
  p.source_bytes_done = 250;
  p.source_bytes_total = 1000;
  EXPECT_DOUBLE_EQ(ingest_eta_seconds(p), 30.0);
  // The first clip was most of the bytes: little is left.
  p.source_bytes_done = 800;
  EXPECT_DOUBLE_EQ(ingest_eta_seconds(p), 10.0 * 200.0 / 800.0);
  // Sizes unknown: by clips.
  p.source_bytes_done = p.source_bytes_total = 0;
  EXPECT_DOUBLE_EQ(ingest_eta_seconds(p), 30.0);
  EXPECT_LT(ingest_eta_seconds(progress(0, 4, 1.0)), 0.0);
}

TEST(ProgressBar, LineShowsClipsFramesRateAndEta) {
  service::IngestProgress p = progress(3, 12, 2.0);
  p.failed = 1;
  const std::string line = ingest_progress_line(p);
  EXPECT_EQ(line.find('\n'), std::string::npos);
  EXPECT_EQ(line.rfind("[######", 0), 0u) << line;  // a quarter of 24 cells
  EXPECT_NE(line.find("3/12 clips"), std::string::npos) << line;
  EXPECT_NE(line.find("1 failed"), std::string::npos) << line;
  EXPECT_NE(line.find("300 frames"), std::string::npos) << line;
  EXPECT_NE(line.find("150 frames/s"), std::string::npos) << line;
  EXPECT_NE(line.find("ETA " + clock_text(6.0)), std::string::npos) << line;

  const std::string none = ingest_progress_line(progress(0, 12, 0.5));
  EXPECT_NE(none.find("ETA --:--"), std::string::npos) << none;
  EXPECT_EQ(none.find("failed"), std::string::npos) << none;
  const std::string last = ingest_progress_line(progress(12, 12, 75.0));
  EXPECT_NE(last.find("[" + std::string(24, '#') + "]"), std::string::npos) << last;
  EXPECT_NE(last.find("in 1:15"), std::string::npos) << last;
  EXPECT_EQ(last.find("ETA"), std::string::npos) << last;
}

TEST(ProgressBar, ClockText) {
  EXPECT_EQ(clock_text(0.0), "0:00");
  EXPECT_EQ(clock_text(59.6), "1:00");
  EXPECT_EQ(clock_text(754.0), "12:34");
  EXPECT_EQ(clock_text(3600.0 + 2 * 60 + 3), "1:02:03");
  EXPECT_EQ(clock_text(-5.0), "0:00");
}

}  // namespace
}  // namespace mocarc::cli
