#include "support/test_support.h"

#include <unistd.h>
#include <atomic>
#include <chrono>
#include <fstream>
#include <sstream>

#include "io/bvh_reader.h"

namespace mocarc::test {

io::MotionFile load_data_bvh(const std::string& name) {
  auto m = io::read_bvh_file(data_file(name).string());
  EXPECT_TRUE(m.ok()) << name << ": " << (m.ok() ? "" : m.error().message);
  if (!m) return {};
  return std::move(*m);
}

TempDir::TempDir() {
  static std::atomic<int> counter{0};
  const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
  path_ = std::filesystem::temp_directory_path() /
          ("mocarc-test-" + std::to_string(::getpid()) + "-" + std::to_string(stamp) + "-" +
           std::to_string(counter++));
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

double rotation_distance(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  // atan2 of the relative rotation stays accurate for tiny angles, where acos(dot) does not.
  const Eigen::Quaterniond r = a.normalized().conjugate() * b.normalized();
  return 2.0 * std::atan2(r.vec().norm(), std::abs(r.w()));
}

void mutate_bytes(std::vector<std::uint8_t>& bytes, std::mt19937& rng) {
  if (bytes.empty()) {
    bytes.push_back(static_cast<std::uint8_t>(rng()));
    return;
  }
  const std::size_t at = rng() % bytes.size();
  switch (rng() % 3) {
    case 0:
      bytes[at] = static_cast<std::uint8_t>(rng());
      break;
    case 1:
      bytes.resize(at);
      break;
    default:
      bytes.insert(bytes.begin() + static_cast<std::ptrdiff_t>(at),
                   static_cast<std::uint8_t>(rng()));
  }
  if (bytes.empty()) bytes.push_back(0);
}

}  // namespace mocarc::test
