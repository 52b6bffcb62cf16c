#include "io/bvh_writer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "io/bvh_reader.h"
#include "motion/pose_channels.h"
#include "support/test_support.h"

namespace mocarc::io {
namespace {

using motion::ChannelType;

// The largest rotation difference (radians) and translation difference (source units) between
// two clips of the same layout.
struct ClipDifference {
  double rotation_rad = 0.0;
  double translation = 0.0;
};

ClipDifference difference(const motion::Clip& a, const motion::Clip& b) {
  ClipDifference d;
  for (std::size_t i = 0; i < a.rotations.size(); ++i) {
    d.rotation_rad =
        std::max(d.rotation_rad, test::rotation_distance(a.rotations[i], b.rotations[i]));
  }
  for (std::size_t i = 0; i < a.translations.size(); ++i) {
    d.translation =
        std::max(d.translation, (a.translations[i] - b.translations[i]).cwiseAbs().maxCoeff());
  }
  return d;
}

// read -> write -> read gives the same skeleton, frame time and frame count, rotations within
// 1e-6 rad (far under 1e-6 of an angle range) and translations exactly.
void expect_round_trip(const MotionFile& original, const std::string& label) {
  const std::string text = write_bvh(original.skeleton, original.clip);
  const Result<MotionFile> again = read_bvh(text, label + " (rewritten)");
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_TRUE(again->skeleton == original.skeleton) << label;
  EXPECT_EQ(again->clip.frame_time_s, original.clip.frame_time_s) << label;
  ASSERT_EQ(again->clip.frame_count, original.clip.frame_count) << label;
  EXPECT_EQ(again->source_channel_count, original.source_channel_count) << label;
  EXPECT_EQ(again->clip.translated_joints, original.clip.translated_joints) << label;
  ASSERT_EQ(again->clip.rotations.size(), original.clip.rotations.size());
  ASSERT_EQ(again->clip.translations.size(), original.clip.translations.size());
  const ClipDifference d = difference(original.clip, again->clip);
  EXPECT_LE(d.rotation_rad, 1e-6) << label;
  EXPECT_EQ(d.translation, 0.0) << label;
}

std::vector<std::filesystem::path> bvh_files_in(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() == ".bvh") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

TEST(BvhWriter, WritesTheConventionalLayout) {
  motion::Skeleton s;
  s.joints.resize(3);
  s.joints[0].name = "Hips";
  s.joints[0].offset = Eigen::Vector3d(0, 0.5, -1.25);
  s.joints[0].channels = {ChannelType::kXposition, ChannelType::kYposition,
                          ChannelType::kZposition, ChannelType::kZrotation,
                          ChannelType::kXrotation, ChannelType::kYrotation};
  s.joints[1].name = "Left Leg";
  s.joints[1].parent = 0;
  s.joints[1].offset = Eigen::Vector3d(1, 0, 0);
  s.joints[1].channels = {ChannelType::kXrotation};
  s.joints[1].end_site = Eigen::Vector3d(0, -2, 0);
  s.joints[2].name = "tail";
  s.joints[2].parent = 0;
  s.joints[2].offset = Eigen::Vector3d(0, 0, -1);
  ASSERT_TRUE(s.validate().ok());

  std::vector<double> rows = {1,   2,   3,   90, 0, 0, -45,  //
                              0.1, 0.2, 0.3, 0,  0, 0, 12.5};
  const motion::Clip clip = motion::clip_from_rows(s, 1.0 / 120.0, rows, 2);
  const std::string text = write_bvh(s, clip);
  EXPECT_EQ(text,
            "HIERARCHY\n"
            "ROOT Hips\n"
            "{\n"
            "\tOFFSET 0 0.5 -1.25\n"
            "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
            "\tJOINT Left Leg\n"
            "\t{\n"
            "\t\tOFFSET 1 0 0\n"
            "\t\tCHANNELS 1 Xrotation\n"
            "\t\tEnd Site\n"
            "\t\t{\n"
            "\t\t\tOFFSET 0 -2 0\n"
            "\t\t}\n"
            "\t}\n"
            "\tJOINT tail\n"
            "\t{\n"
            "\t\tOFFSET 0 0 -1\n"
            "\t\tCHANNELS 0\n"
            "\t}\n"
            "}\n"
            "MOTION\n"
            "Frames: 2\n"
            "Frame Time: 0.008333333333333333\n"
            "1 2 3 90 0 0 -45\n"
            "0.1 0.2 0.3 0 0 0 12.5\n");

  std::ostringstream stream;
  write_bvh(stream, s, clip);
  EXPECT_EQ(stream.str(), text);
}

TEST(BvhWriter, WritesAnEmptyClip) {
  const Result<MotionFile> file =
      read_bvh_file(test::data_file("fixtures/rest_one_frame.bvh").string());
  ASSERT_TRUE(file.ok()) << file.error().message;
  const motion::Clip empty = file->clip.slice(0, 0);
  const std::string text = write_bvh(file->skeleton, empty);
  EXPECT_NE(text.find("MOTION\nFrames: 0\nFrame Time: 0.041667\n"), std::string::npos);
  const Result<MotionFile> again = read_bvh(text, "empty.bvh");
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(again->clip.frame_count, 0u);
  EXPECT_TRUE(again->skeleton == file->skeleton);
}

TEST(BvhWriter, RoundTripsEveryFixture) {
  std::vector<std::filesystem::path> files = bvh_files_in(test::data_dir());
  const std::vector<std::filesystem::path> fixtures = bvh_files_in(test::data_dir() / "fixtures");
  files.insert(files.end(), fixtures.begin(), fixtures.end());
  ASSERT_EQ(files.size(), 11u);  // 4 in tests/data, 7 in fixtures/
  for (const auto& path : files) {
    const Result<MotionFile> file = read_bvh_file(path.string());
    ASSERT_TRUE(file.ok()) << file.error().message;
    expect_round_trip(*file, path.filename().string());
  }
}

TEST(BvhWriter, KeepsFilesSmall) {
  // The CMU source prints 4 decimals; the rewrite must not be much larger.
  const std::string path = test::data_file("02_01.bvh").string();
  const Result<MotionFile> file = read_bvh_file(path);
  ASSERT_TRUE(file.ok()) << file.error().message;
  const std::string text = write_bvh(file->skeleton, file->clip);
  const auto source_bytes = std::filesystem::file_size(path);
  EXPECT_LT(text.size(), source_bytes * 3 / 2) << text.size() << " vs " << source_bytes;
}

TEST(BvhWriter, RoundTripsRandomPoses) {
  // Every rotation order and subset, position channels in odd places, random angles over the
  // whole range and translations with full double precision.
  motion::Skeleton s;
  const std::vector<std::vector<ChannelType>> layouts = {
      {ChannelType::kXposition, ChannelType::kYposition, ChannelType::kZposition,
       ChannelType::kYrotation, ChannelType::kXrotation, ChannelType::kZrotation},
      {ChannelType::kXrotation, ChannelType::kYrotation, ChannelType::kZrotation},
      {ChannelType::kYrotation, ChannelType::kZrotation, ChannelType::kXrotation},
      {ChannelType::kZrotation, ChannelType::kXrotation, ChannelType::kYrotation},
      {ChannelType::kXrotation, ChannelType::kZrotation, ChannelType::kYrotation},
      {ChannelType::kZrotation, ChannelType::kYrotation, ChannelType::kXrotation},
      {ChannelType::kZrotation, ChannelType::kXposition, ChannelType::kYrotation},
      {ChannelType::kYrotation},
      {ChannelType::kYposition},
      {},
  };
  for (std::size_t j = 0; j < layouts.size(); ++j) {
    motion::Joint joint;
    joint.name = "joint " + std::to_string(j);
    joint.parent = static_cast<int>(j) - 1;
    joint.offset = Eigen::Vector3d(0.1 * j, 1.0 / 3.0, -2.0 / 7.0);
    joint.channels = layouts[j];
    s.joints.push_back(joint);
  }
  s.joints.back().end_site = Eigen::Vector3d(0, 1e-3, 0);
  ASSERT_TRUE(s.validate().ok());

  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-180.0, 180.0), position(-500.0, 500.0);
  const int channel_count = s.channel_count();
  const std::size_t frames = 200;
  std::vector<double> rows(frames * channel_count);
  for (std::size_t f = 0; f < frames; ++f) {
    int c = 0;
    for (const motion::Joint& joint : s.joints) {
      for (ChannelType type : joint.channels) {
        rows[f * channel_count + c++] = motion::is_rotation(type) ? angle(rng) : position(rng);
      }
    }
  }
  MotionFile original;
  original.skeleton = s;
  original.clip = motion::clip_from_rows(s, 0.1, rows, frames);
  original.source_channel_count = channel_count;
  expect_round_trip(original, "random");
}

TEST(BvhWriter, RoundTripsCorpusSamples) {
  MOCARC_SKIP_WITHOUT_CORPUS();
  int count = 0;
  for (const char* folder : {"cmu", "bandai1", "xia", "fixtures"}) {
    for (const auto& path : bvh_files_in(test::corpus_dir() / folder)) {
      const Result<MotionFile> file = read_bvh_file(path.string());
      ASSERT_TRUE(file.ok()) << file.error().message;
      // The first frames and a stretch from the middle keep this fast.
      const std::size_t n = file->clip.frame_count;
      const std::size_t take = std::min<std::size_t>(n, 40);
      for (const std::size_t first : {std::size_t{0}, (n - take) / 2}) {
        MotionFile part;
        part.skeleton = file->skeleton;
        part.clip = file->clip.slice(first, take);
        part.source_channel_count = file->source_channel_count;
        expect_round_trip(part, path.string() + " @" + std::to_string(first));
      }
      ++count;
    }
  }
  EXPECT_EQ(count, 288);
}

}  // namespace
}  // namespace mocarc::io
