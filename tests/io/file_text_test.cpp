#include "io/file_text.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "io/motion_file.h"
#include "support/test_support.h"

namespace mocarc::io {
namespace {

TEST(FileText, ReadsBytesExactly) {
  test::TempDir dir;
  std::string bytes;
  for (int i = 0; i < 70000; ++i) bytes += static_cast<char>(i * 7 % 256);  // NULs, CRs, high bytes
  test::write_text(dir / "blob.bin", bytes);
  const Result<std::string> text = read_file_text((dir / "blob.bin").string());
  ASSERT_TRUE(text.ok()) << text.error().message;
  EXPECT_EQ(*text, bytes);
}

TEST(FileText, ReadsAnEmptyFile) {
  test::TempDir dir;
  test::write_text(dir / "empty.bvh", "");
  const Result<std::string> text = read_file_text((dir / "empty.bvh").string());
  ASSERT_TRUE(text.ok()) << text.error().message;
  EXPECT_TRUE(text->empty());
}

TEST(FileText, MissingFileNamesThePath) {
  const Result<std::string> text = read_file_text("/nonexistent/dir/walk.bvh");
  ASSERT_FALSE(text.ok());
  EXPECT_EQ(text.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(text.error().message, "/nonexistent/dir/walk.bvh: no such file");
}

TEST(FileText, DirectoryIsAnError) {
  test::TempDir dir;
  const Result<std::string> text = read_file_text(dir.path().string());
  ASSERT_FALSE(text.ok());
  EXPECT_NE(text.error().message.find(dir.path().string() + ": is a directory"), std::string::npos);
}

TEST(FileText, PathThroughAFileIsAnError) {
  test::TempDir dir;
  test::write_text(dir / "plain.txt", "x");
  const std::string path = (dir / "plain.txt" / "walk.bvh").string();
  const Result<std::string> text = read_file_text(path);
  ASSERT_FALSE(text.ok());
  EXPECT_EQ(text.error().message.rfind(path + ": ", 0), 0u) << text.error().message;
}

TEST(FileText, RefusesFilesOverTheCap) {
  // A sparse file one byte over the cap: refused from its size, before any reading.
  test::TempDir dir;
  const auto path = dir / "huge.bvh";
  test::write_text(path, "");
  std::error_code ec;
  std::filesystem::resize_file(path, ReadLimits::kMaxFileBytes + 1, ec);
  ASSERT_FALSE(ec) << ec.message();
  const Result<std::string> text = read_file_text(path.string());
  ASSERT_FALSE(text.ok());
  EXPECT_EQ(text.error().code, ErrorCode::kInvalidInput);
  EXPECT_NE(text.error().message.find(path.string() + ": file is 4294967297 bytes"),
            std::string::npos)
      << text.error().message;
  EXPECT_NE(text.error().message.find("over the limit of 4294967296 bytes"), std::string::npos);
}

}  // namespace
}  // namespace mocarc::io
