#include "service/source_scan.h"

#include <gtest/gtest.h>

#include "support/test_support.h"

namespace mocarc::service {
namespace {

namespace fs = std::filesystem;

TEST(SourceScan, NamesAreRelativePathsWithoutExtension) {
  test::TempDir dir;
  fs::create_directories(dir / "lab" / "walks");
  fs::create_directories(dir / "lab" / "asf");
  test::write_text(dir / "lab" / "walks" / "a.bvh", "");
  test::write_text(dir / "lab" / "b.BVH", "");
  test::write_text(dir / "lab" / "notes.txt", "");
  test::write_text(dir / "lab" / "asf" / "07.asf", "");
  test::write_text(dir / "lab" / "asf" / "07_01.amc", "");
  const auto items = scan_sources(
      {(dir / "lab").string(), (dir / "lab" / "walks" / "a.bvh").string()}, std::nullopt);
  ASSERT_EQ(items.size(), 4u);
  EXPECT_EQ(items[0].name, "asf/07_01");
  EXPECT_EQ(items[0].asf_path, (dir / "lab" / "asf" / "07.asf").string());
  EXPECT_EQ(items[1].name, "b");
  EXPECT_EQ(items[2].name, "walks/a");
  EXPECT_EQ(items[3].name, "a");  // a file argument's name is its stem
  for (const auto& i : items) EXPECT_TRUE(i.problem.empty()) << i.name << ": " << i.problem;
}

TEST(SourceScan, ProblemsAreReportedPerItem) {
  test::TempDir dir;
  test::write_text(dir / "lonely.amc", "");
  test::write_text(dir / "x.asf", "");
  const auto missing = scan_sources({(dir / "nope").string()}, std::nullopt);
  ASSERT_EQ(missing.size(), 1u);
  EXPECT_EQ(missing[0].problem, "no such file or folder");
  const auto asf = scan_sources({(dir / "x.asf").string()}, std::nullopt);
  ASSERT_EQ(asf.size(), 1u);
  EXPECT_NE(asf[0].problem.find("skeleton only"), std::string::npos);
  const auto with_override =
      scan_sources({(dir / "lonely.amc").string()}, std::string("/elsewhere/s.asf"));
  ASSERT_EQ(with_override.size(), 1u);
  EXPECT_EQ(with_override[0].asf_path, "/elsewhere/s.asf");
}

}  // namespace
}  // namespace mocarc::service
