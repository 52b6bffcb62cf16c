// Shared helpers for the test suites: data paths, the corpus skip, matchers.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "io/motion_file.h"

namespace mocarc::test {

// tests/data in the source tree.
inline std::filesystem::path data_dir() { return MOCARC_TEST_DATA_DIR; }
inline std::filesystem::path data_file(const std::string& name) { return data_dir() / name; }
// ../shared/corpus beside the repository; may be absent.
inline std::filesystem::path corpus_dir() { return MOCARC_CORPUS_DIR; }
inline bool corpus_present() { return std::filesystem::is_directory(corpus_dir()); }
// scripts/ in the source tree (pg_cluster.sh).
inline std::filesystem::path scripts_dir() { return MOCARC_SCRIPTS_DIR; }
// The built mocarc executable.
inline std::string mocarc_binary() { return MOCARC_BINARY; }

// A fresh empty directory under the system temp dir, removed by the destructor.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

std::string read_text(const std::filesystem::path& path);
// A BVH file of tests/data, parsed; a test failure (and an empty file) if it does not parse.
io::MotionFile load_data_bvh(const std::string& name);
void write_text(const std::filesystem::path& path, const std::string& text);

// One random edit of `bytes`: a byte replaced, the tail cut, or a byte inserted (never empty
// after it). For parsers meeting hostile input under a good checksum.
void mutate_bytes(std::vector<std::uint8_t>& bytes, std::mt19937& rng);

// Angle between two rotations, in radians (q and -q are the same rotation).
double rotation_distance(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

}  // namespace mocarc::test

#define MOCARC_SKIP_WITHOUT_CORPUS()                                                   \
  do {                                                                                 \
    if (!::mocarc::test::corpus_present())                                             \
      GTEST_SKIP() << "corpus not found at " << ::mocarc::test::corpus_dir()           \
                   << " (../shared/corpus beside the repository); this test needs it"; \
  } while (0)

#define EXPECT_QUAT_NEAR(a, b, tol_rad) \
  EXPECT_LE(::mocarc::test::rotation_distance((a), (b)), (tol_rad))
