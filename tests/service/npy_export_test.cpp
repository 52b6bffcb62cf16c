// NumPy .npy files of a range (service/npy_export.h): the header numpy expects, float32 values
// in CSV's order, and positions in JSON's.
#include "service/npy_export.h"

#include <gtest/gtest.h>

#include <cstring>
#include <sstream>

#include "motion/kinematics.h"
#include "motion/pose_channels.h"
#include "support/test_support.h"

namespace mocarc::service {
namespace {

std::string header_dict(const std::string& file) {
  const std::size_t length = static_cast<unsigned char>(file[8]) |
                             static_cast<std::size_t>(static_cast<unsigned char>(file[9])) << 8;
  return file.substr(10, length);
}

TEST(NpyExport, ChannelsAreFloat32RowsInCsvOrder) {
  const io::MotionFile motion = test::load_data_bvh("02_01.bvh");
  std::ostringstream out;
  write_npy_channels(out, motion.skeleton, motion.clip);
  const std::string file = out.str();
  ASSERT_GT(file.size(), 10u);
  EXPECT_EQ(file.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8));
  const std::string dict = header_dict(file);
  const std::size_t channels = static_cast<std::size_t>(motion.skeleton.channel_count());
  EXPECT_EQ(dict.rfind("{'descr': '<f4', 'fortran_order': False, 'shape': (" +
                           std::to_string(motion.clip.frame_count) + ", " +
                           std::to_string(channels) + "), }",
                       0),
            0u)
      << dict;
  EXPECT_EQ(dict.back(), '\n');
  EXPECT_EQ((10 + dict.size()) % 64, 0u);
  ASSERT_EQ(file.size(), 10 + dict.size() + 4 * motion.clip.frame_count * channels);
  EXPECT_EQ(file.size(), npy_channels_bytes(motion.skeleton, motion.clip.frame_count));
  const std::vector<double> rows = motion::PoseChannels(motion.skeleton).all_rows(motion.clip);
  for (std::size_t i = 0; i < rows.size(); i += 997) {
    float value = 0;
    std::memcpy(&value, file.data() + 10 + dict.size() + 4 * i, 4);
    EXPECT_EQ(value, static_cast<float>(rows[i])) << i;
  }
  const std::vector<std::string> names = channel_names(motion.skeleton);
  ASSERT_EQ(names.size(), channels);
  EXPECT_EQ(names[0], motion.skeleton.joints[0].name + ".Xposition");
}

TEST(NpyExport, PositionsAreJointsThenEndSites) {
  const io::MotionFile motion = test::load_data_bvh("dataset-1_dash_normal_001.bvh");
  std::ostringstream out;
  write_npy_positions(out, motion.skeleton, motion.clip);
  const std::string file = out.str();
  const std::string dict = header_dict(file);
  const motion::ForwardKinematics fk(motion.skeleton);
  const auto points = static_cast<std::size_t>(fk.point_count());
  EXPECT_NE(dict.find("'shape': (" + std::to_string(motion.clip.frame_count) + ", " +
                      std::to_string(points) + ", 3)"),
            std::string::npos)
      << dict;
  EXPECT_EQ(file.size(), npy_positions_bytes(motion.skeleton, motion.clip.frame_count));
  EXPECT_EQ(point_names(motion.skeleton).size(), points);
  const auto all = fk.all_positions(motion.clip);
  const std::size_t last = all.size() - 1;
  float xyz[3];
  std::memcpy(xyz, file.data() + 10 + dict.size() + 12 * last, 12);
  EXPECT_EQ(xyz[0], static_cast<float>(all[last].x()));
  EXPECT_EQ(xyz[2], static_cast<float>(all[last].z()));
}

}  // namespace
}  // namespace mocarc::service
