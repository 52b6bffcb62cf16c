#include "io/output_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>

#include "support/test_support.h"

namespace mocarc::io {
namespace {

namespace fs = std::filesystem;

// The names in `dir` (a partial file left behind shows up here).
std::vector<std::string> entries(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

Status write_through(const std::string& path, const std::string& text) {
  auto out = OutputFile::open(path);
  if (!out) return out.error();
  out->stream() << text;
  return out->commit();
}

TEST(OutputFile, NewFileIsWrittenBesideAndRenamedIntoPlace) {
  test::TempDir dir;
  const std::string path = dir / "out.csv";
  auto out = OutputFile::open(path);
  ASSERT_TRUE(out.ok()) << out.error().message;
  EXPECT_EQ(out->mode(), OutputFile::Mode::kReplace);
  out->stream() << "a,b\n";
  // Until the commit the target does not exist: only the partial file beside it.
  EXPECT_FALSE(fs::exists(path));
  ASSERT_EQ(entries(dir.path()).size(), 1u);
  ASSERT_TRUE(out->commit().ok());
  EXPECT_EQ(test::read_text(path), "a,b\n");
  EXPECT_EQ(entries(dir.path()), std::vector<std::string>{"out.csv"});
}

TEST(OutputFile, RegularFileIsReplacedWholeAndKeepsItsPermissions) {
  test::TempDir dir;
  const std::string path = dir / "out.csv";
  test::write_text(path, "old contents that are longer than the new ones\n");
  fs::permissions(path, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  ASSERT_TRUE(write_through(path, "new\n").ok());
  EXPECT_EQ(test::read_text(path), "new\n");
  EXPECT_EQ(fs::status(path).permissions() & fs::perms::mask,
            fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  EXPECT_EQ(entries(dir.path()), std::vector<std::string>{"out.csv"});
}

TEST(OutputFile, UncommittedOutputLeavesTheOldFileAndNoPartialFile) {
  test::TempDir dir;
  const std::string path = dir / "out.csv";
  test::write_text(path, "old\n");
  {
    auto out = OutputFile::open(path);
    ASSERT_TRUE(out.ok());
    out->stream() << "half of the new";
  }  // dropped: a failure between open and commit
  EXPECT_EQ(test::read_text(path), "old\n");
  EXPECT_EQ(entries(dir.path()), std::vector<std::string>{"out.csv"});
}

TEST(OutputFile, SymlinkIsFollowedAndStaysALink) {
  test::TempDir dir;
  fs::create_directories(dir / "real");
  const fs::path target = dir / "real" / "data.csv";
  test::write_text(target, "old\n");
  const fs::path link = dir / "link.csv";
  fs::create_symlink(fs::path("real") / "data.csv", link);  // relative, as links often are
  // A chain of two links ends at the same file.
  const fs::path link2 = dir / "link2.csv";
  fs::create_symlink(link, link2);

  auto out = OutputFile::open(link2.string());
  ASSERT_TRUE(out.ok()) << out.error().message;
  EXPECT_EQ(fs::path(out->target()).lexically_normal(), target.lexically_normal());
  out->stream() << "new\n";
  ASSERT_TRUE(out->commit().ok());
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_TRUE(fs::is_symlink(link2));
  EXPECT_EQ(fs::read_symlink(link), fs::path("real") / "data.csv");
  EXPECT_EQ(test::read_text(target), "new\n");
  EXPECT_EQ(entries(dir / "real"), std::vector<std::string>{"data.csv"});
}

TEST(OutputFile, DanglingSymlinkCreatesItsTarget) {
  test::TempDir dir;
  const fs::path link = dir / "link.csv";
  fs::create_symlink("made.csv", link);
  ASSERT_TRUE(write_through(link.string(), "x\n").ok());
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(test::read_text(dir / "made.csv"), "x\n");
}

TEST(OutputFile, SymlinkLoopIsRefused) {
  test::TempDir dir;
  fs::create_symlink("b", dir / "a");
  fs::create_symlink("a", dir / "b");
  auto out = OutputFile::open((dir / "a").string());
  ASSERT_FALSE(out.ok());
  EXPECT_NE(out.error().message.find("symbolic links"), std::string::npos) << out.error().message;
}

TEST(OutputFile, DirectoryIsRefusedWithAClearMessage) {
  test::TempDir dir;
  const std::string path = dir / "folder";
  fs::create_directories(path);
  auto out = OutputFile::open(path);
  ASSERT_FALSE(out.ok());
  EXPECT_EQ(out.error().code, ErrorCode::kUsage);
  EXPECT_NE(out.error().message.find(path + ": is a directory"), std::string::npos)
      << out.error().message;
  EXPECT_TRUE(fs::is_directory(path));
  EXPECT_EQ(entries(dir.path()), std::vector<std::string>{"folder"});
}

TEST(OutputFile, MissingFolderIsAClearError) {
  test::TempDir dir;
  const std::string path = dir / "no" / "such" / "out.csv";
  auto out = OutputFile::open(path);
  ASSERT_FALSE(out.ok());
  EXPECT_EQ(out.error().code, ErrorCode::kNotFound);
  EXPECT_NE(
      out.error().message.find("folder " + (dir / "no" / "such").string() + " does not exist"),
      std::string::npos)
      << out.error().message;
  EXPECT_FALSE(fs::exists(dir / "no"));
}

TEST(OutputFile, FifoIsWrittenStraightAndStaysAFifo) {
  test::TempDir dir;
  const std::string path = dir / "pipe";
  if (::mkfifo(path.c_str(), 0600) != 0) {
    GTEST_SKIP() << "mkfifo is not allowed here: " << std::strerror(errno);
  }
  std::string received;
  // The write side's open waits for a reader, so the reader runs beside it.
  std::thread reader([&] {
    std::ifstream in(path, std::ios::binary);
    received.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  });
  auto out = OutputFile::open(path);
  ASSERT_TRUE(out.ok()) << out.error().message;
  EXPECT_EQ(out->mode(), OutputFile::Mode::kInPlace);
  out->stream() << "through the pipe\n";
  const Status st = out->commit();
  reader.join();
  ASSERT_TRUE(st.ok()) << st.error().message;
  EXPECT_EQ(received, "through the pipe\n");
  EXPECT_TRUE(fs::is_fifo(path));
  EXPECT_EQ(entries(dir.path()), std::vector<std::string>{"pipe"});
}

TEST(OutputFile, DeviceNodeIsWrittenStraightAndStaysADevice) {
  test::TempDir dir;
  const std::string path = dir / "null";
  // The null device's numbers (1, 3); making one needs CAP_MKNOD, and opening it a filesystem
  // mounted without nodev.
  if (::mknod(path.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0) {
    GTEST_SKIP() << "mknod is not allowed here: " << std::strerror(errno);
  }
  if (!std::ofstream(path)) GTEST_SKIP() << "device nodes cannot be opened in " << dir.path();
  auto out = OutputFile::open(path);
  ASSERT_TRUE(out.ok()) << out.error().message;
  EXPECT_EQ(out->mode(), OutputFile::Mode::kInPlace);
  out->stream() << "into nothing\n";
  ASSERT_TRUE(out->commit().ok());
  EXPECT_TRUE(fs::is_character_file(path));
  EXPECT_EQ(entries(dir.path()), std::vector<std::string>{"null"});
}

TEST(OutputFile, SymlinkToADeviceWritesTheDevice) {
  test::TempDir dir;
  const fs::path link = dir / "to-null";
  fs::create_symlink("/dev/null", link);
  auto out = OutputFile::open(link.string());
  ASSERT_TRUE(out.ok()) << out.error().message;
  EXPECT_EQ(out->mode(), OutputFile::Mode::kInPlace);
  out->stream() << "gone\n";
  ASSERT_TRUE(out->commit().ok());
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
}

}  // namespace
}  // namespace mocarc::io
