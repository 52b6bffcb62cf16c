#include "io/bvh_reader.h"

#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "io/file_text.h"
#include "support/test_support.h"

namespace mocarc::io {
namespace {

using motion::ChannelType;

Eigen::Quaterniond axis_angle_deg(double degrees, const Eigen::Vector3d& axis) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(degrees * std::numbers::pi / 180.0, axis));
}

// A small valid file: a root with 6 channels, one joint with 3, an End Site; 2 frames.
const char* const kSmall =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "\tOFFSET 0 0 0\n"
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
    "\tJOINT Spine\n"
    "\t{\n"
    "\t\tOFFSET 0 10 0\n"
    "\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
    "\t\tEnd Site\n"
    "\t\t{\n"
    "\t\t\tOFFSET 0 5 0\n"
    "\t\t}\n"
    "\t}\n"
    "}\n"
    "MOTION\n"
    "Frames: 2\n"
    "Frame Time: 0.0333333\n"
    "1 2 3 0 0 90 10 0 0\n"
    "4 5 6 0 0 0 0 0 -30\n";

// A hierarchy header for rejection tests that only vary the MOTION section (9 channels).
const std::string kSmallHierarchy(kSmall, std::strstr(kSmall, "MOTION\n"));

Result<MotionFile> read(const std::string& text) { return read_bvh(text, "t.bvh"); }

// Expects `text` to be rejected with a message that starts with "t.bvh:LINE:COL: " and
// contains `what`.
void expect_rejected(const std::string& text, int line, int column, const std::string& what) {
  const Result<MotionFile> result = read(text);
  ASSERT_FALSE(result.ok()) << "accepted:\n" << text.substr(0, 400);
  const std::string prefix = "t.bvh:" + std::to_string(line) + ":" + std::to_string(column) + ": ";
  const std::string& message = result.error().message;
  EXPECT_EQ(message.rfind(prefix, 0), 0u)
      << "message: " << message << "\nwanted prefix: " << prefix;
  EXPECT_NE(message.find(what), std::string::npos)
      << "message: " << message << "\nwanted: " << what;
  EXPECT_EQ(result.error().code, ErrorCode::kInvalidInput);
}

// --- what the reader accepts -------------------------------------------------------------

TEST(BvhReader, ReadsSmallFileValues) {
  const Result<MotionFile> file = read(kSmall);
  ASSERT_TRUE(file.ok()) << file.error().message;
  const motion::Skeleton& s = file->skeleton;
  ASSERT_EQ(s.joint_count(), 2);
  EXPECT_EQ(s.joints[0].name, "Hips");
  EXPECT_EQ(s.joints[1].name, "Spine");
  EXPECT_EQ(s.joints[1].parent, 0);
  EXPECT_EQ(s.joints[1].offset, Eigen::Vector3d(0, 10, 0));
  ASSERT_TRUE(s.joints[1].end_site.has_value());
  EXPECT_EQ(*s.joints[1].end_site, Eigen::Vector3d(0, 5, 0));
  EXPECT_FALSE(s.joints[0].end_site.has_value());
  EXPECT_EQ(s.joints[1].channels,
            (std::vector<ChannelType>{ChannelType::kZrotation, ChannelType::kXrotation,
                                      ChannelType::kYrotation}));
  EXPECT_EQ(file->format, "bvh");
  EXPECT_EQ(file->source_channel_count, 9);

  const motion::Clip& clip = file->clip;
  EXPECT_EQ(clip.frame_count, 2u);
  EXPECT_EQ(clip.frame_time_s, 0.0333333);
  EXPECT_EQ(clip.joint_count, 2);
  EXPECT_EQ(clip.translated_joints, std::vector<int>{0});
  ASSERT_EQ(clip.rotations.size(), 4u);
  ASSERT_EQ(clip.translations.size(), 2u);
  EXPECT_EQ(clip.frame_translations(0)[0], Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(clip.frame_translations(1)[0], Eigen::Vector3d(4, 5, 6));
  // Frame 0: root Xrotation 90; Spine Zrotation 10. Frame 1: Spine Yrotation -30.
  EXPECT_QUAT_NEAR(clip.frame_rotations(0)[0], axis_angle_deg(90, Eigen::Vector3d::UnitX()), 1e-12);
  EXPECT_QUAT_NEAR(clip.frame_rotations(0)[1], axis_angle_deg(10, Eigen::Vector3d::UnitZ()), 1e-12);
  EXPECT_QUAT_NEAR(clip.frame_rotations(1)[0], Eigen::Quaterniond::Identity(), 1e-12);
  EXPECT_QUAT_NEAR(clip.frame_rotations(1)[1], axis_angle_deg(-30, Eigen::Vector3d::UnitY()),
                   1e-12);
}

TEST(BvhReader, ChecksCmuFixtureByHand) {
  // tests/data/02_01.bvh (CMU subject 02, see PROVENANCE in the corpus): "Frames: 344",
  // "Frame Time: .0083333", 31 joints, 7 End Sites, first row "10.4194 16.7048 -30.1003 0 0 0
  // 0 0 0 -21 0 0 ..." with LeftUpLeg (joint 2) at Zrotation -21.
  const Result<MotionFile> file = read_bvh_file(test::data_file("02_01.bvh").string());
  ASSERT_TRUE(file.ok()) << file.error().message;
  EXPECT_EQ(file->clip.frame_count, 344u);
  EXPECT_EQ(file->clip.frame_time_s, 0.0083333);
  EXPECT_EQ(file->skeleton.joint_count(), 31);
  EXPECT_EQ(file->skeleton.point_count(), 31 + 7);
  EXPECT_EQ(file->source_channel_count, 6 + 30 * 3);
  EXPECT_EQ(file->skeleton.joints[2].name, "LeftUpLeg");
  EXPECT_EQ(file->skeleton.joints[2].offset, Eigen::Vector3d(1.65674, -1.80282, 0.62477));
  EXPECT_EQ(file->clip.frame_translations(0)[0], Eigen::Vector3d(10.4194, 16.7048, -30.1003));
  EXPECT_QUAT_NEAR(file->clip.frame_rotations(0)[2], axis_angle_deg(-21, Eigen::Vector3d::UnitZ()),
                   1e-12);
}

TEST(BvhReader, ChecksFixturesByHand) {
  const Result<MotionFile> sinus =
      read_bvh_file(test::data_file("fixtures/sinusoidal.bvh").string());
  ASSERT_TRUE(sinus.ok()) << sinus.error().message;
  EXPECT_EQ(sinus->clip.frame_count, 120u);
  EXPECT_EQ(sinus->clip.frame_time_s, 0.016666666666666666);
  ASSERT_EQ(sinus->skeleton.joint_count(), 4);
  EXPECT_FALSE(sinus->skeleton.joints[3].end_site.has_value());  // a leaf without End Site
  // First row "-3.0 6.0 5.0 0.0 0.0 0.0 0.0 0.0 0.0 -90.0 ...": child2 Xrotation -90.
  EXPECT_EQ(sinus->clip.frame_translations(0)[0], Eigen::Vector3d(-3, 6, 5));
  EXPECT_QUAT_NEAR(sinus->clip.frame_rotations(0)[2], axis_angle_deg(-90, Eigen::Vector3d::UnitX()),
                   1e-12);

  const Result<MotionFile> mixamo =
      read_bvh_file(test::data_file("fixtures/mixamo_colon_names.bvh").string());
  ASSERT_TRUE(mixamo.ok()) << mixamo.error().message;
  EXPECT_EQ(mixamo->skeleton.joints[0].name, "mixamorig:Hips");
  EXPECT_EQ(mixamo->skeleton.joints[1].offset, Eigen::Vector3d(0.0, 9.9235, -1.2273));
  EXPECT_EQ(mixamo->clip.frame_count, 69u);

  const Result<MotionFile> games =
      read_bvh_file(test::data_file("fixtures/games105_spaces_no_final_newline.bvh").string());
  ASSERT_TRUE(games.ok()) << games.error().message;
  EXPECT_EQ(games->clip.frame_count, 45u);
  EXPECT_EQ(games->clip.frame_time_s, 0.016667);
  EXPECT_EQ(games->skeleton.joints[0].name, "RootJoint");

  const Result<MotionFile> bandai =
      read_bvh_file(test::data_file("dataset-1_walk_normal_002.bvh").string());
  ASSERT_TRUE(bandai.ok()) << bandai.error().message;
  EXPECT_EQ(bandai->clip.frame_count, 31u);
  EXPECT_EQ(bandai->skeleton.joint_count(), 22);
  EXPECT_EQ(bandai->source_channel_count, 22 * 6);
  EXPECT_EQ(bandai->clip.translated_joints.size(), 22u);
}

TEST(BvhReader, LoadsEveryTestDataFile) {
  int count = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(test::data_dir())) {
    if (entry.path().extension() != ".bvh" ||
        entry.path().string().find("malformed") != std::string::npos) {
      continue;
    }
    const Result<MotionFile> file = read_bvh_file(entry.path().string());
    EXPECT_TRUE(file.ok()) << entry.path() << ": " << file.error().message;
    if (file.ok()) {
      EXPECT_GT(file->clip.frame_count, 0u) << entry.path();
      EXPECT_EQ(file->clip.rotations.size(), file->clip.frame_count * file->skeleton.joints.size());
    }
    ++count;
  }
  EXPECT_EQ(count, 11);  // 4 in tests/data, 7 in fixtures/
}

TEST(BvhReader, LoadsEveryCorpusFile) {
  MOCARC_SKIP_WITHOUT_CORPUS();
  int count = 0;
  std::size_t frames = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(test::corpus_dir())) {
    if (entry.path().extension() != ".bvh") continue;
    const Result<MotionFile> file = read_bvh_file(entry.path().string());
    EXPECT_TRUE(file.ok()) << entry.path() << ": " << file.error().message;
    if (file.ok()) frames += file->clip.frame_count;
    ++count;
  }
  // cmu 98 + bandai1 174 + xia 9 + fixtures 7.
  EXPECT_EQ(count, 288);
  EXPECT_GT(frames, 121'380u + 31'914u);
}

TEST(BvhReader, AcceptsTheGrammarAsRealFilesWriteIt) {
  // CRLF, spaces and tabs mixed, names with spaces, dots and colons, "JOINT name {" on one line,
  // a joint with 0 channels, one with a 2-axis subset, position channels on a non-root joint,
  // a leaf without End Site, scientific notation, '+' signs, several blanks after "Frames:" and
  // "Frame Time:", no final newline.
  const std::string text =
      "\xEF\xBB\xBFHIERARCHY\r\n"
      "ROOT   my root.01 \r\n"
      "{\r\n"
      "  OFFSET\t1e1 -2.5E-1 +3\r\n"
      "  CHANNELS 3 Zrotation Xrotation Yrotation\r\n"
      "  JOINT rig:Left Arm {\r\n"
      "\t  OFFSET .5 0 0\r\n"
      "    CHANNELS 0\r\n"
      "    JOINT hand\r\n"
      "    {\r\n"
      "      OFFSET 1 0 0\r\n"
      "      CHANNELS 2 Yrotation Xrotation\r\n"
      "      End Site\r\n"
      "      {\r\n"
      "        OFFSET 0 1 0\r\n"
      "      }\r\n"
      "    }\r\n"
      "  }\r\n"
      "  JOINT slider\r\n"
      "  {\r\n"
      "    OFFSET 4 0 2\r\n"
      "    CHANNELS 4 Xrotation Zposition Yposition Zrotation\r\n"
      "  }\r\n"
      "  JOINT bare\r\n"
      "  {\r\n"
      "    OFFSET 0 0 3\r\n"
      "  }\r\n"
      "}\r\n"
      "MOTION\r\n"
      "Frames: \t  3\r\n"
      "Frame Time:  \t 1.0E-2\r\n"
      "90 0 0  0 0  0 0 0 0\r\n"
      "\r\n"
      "\t0 0 0 \t 45 -30  10 7.5e-1 -1e+2 20\r\n"
      "0 0 0 0 0 0 0 0 0";
  const Result<MotionFile> file = read(text);
  ASSERT_TRUE(file.ok()) << file.error().message;
  const motion::Skeleton& s = file->skeleton;
  ASSERT_EQ(s.joint_count(), 5);
  EXPECT_EQ(s.joints[0].name, "my root.01");
  EXPECT_EQ(s.joints[0].offset, Eigen::Vector3d(10, -0.25, 3));
  EXPECT_EQ(s.joints[1].name, "rig:Left Arm");
  EXPECT_EQ(s.joints[1].offset, Eigen::Vector3d(0.5, 0, 0));
  EXPECT_TRUE(s.joints[1].channels.empty());
  EXPECT_EQ(s.joints[2].name, "hand");
  EXPECT_EQ(s.joints[2].parent, 1);
  EXPECT_EQ(s.joints[3].name, "slider");
  EXPECT_EQ(s.joints[3].parent, 0);
  EXPECT_EQ(s.joints[4].name, "bare");
  EXPECT_TRUE(s.joints[4].channels.empty());
  EXPECT_FALSE(s.joints[4].end_site.has_value());
  EXPECT_EQ(file->clip.frame_count, 3u);
  EXPECT_EQ(file->clip.frame_time_s, 0.01);
  EXPECT_EQ(file->clip.translated_joints, std::vector<int>{3});
  EXPECT_QUAT_NEAR(file->clip.frame_rotations(0)[0], axis_angle_deg(90, Eigen::Vector3d::UnitZ()),
                   1e-12);
  // Frame 1: hand Y 45 then X -30; slider X 10, Z pos 0.75, Y pos -100, Z rot 20.
  const Eigen::Quaterniond hand =
      axis_angle_deg(45, Eigen::Vector3d::UnitY()) * axis_angle_deg(-30, Eigen::Vector3d::UnitX());
  EXPECT_QUAT_NEAR(file->clip.frame_rotations(1)[2], hand, 1e-12);
  const Eigen::Quaterniond slider =
      axis_angle_deg(10, Eigen::Vector3d::UnitX()) * axis_angle_deg(20, Eigen::Vector3d::UnitZ());
  EXPECT_QUAT_NEAR(file->clip.frame_rotations(1)[3], slider, 1e-12);
  EXPECT_EQ(file->clip.frame_translations(1)[0], Eigen::Vector3d(4, -100, 0.75));
  EXPECT_EQ(file->clip.frame_translations(0)[0], Eigen::Vector3d(4, 0, 0));  // X from the offset
}

TEST(BvhReader, AcceptsFramesZeroAndCompactHeaders) {
  const Result<MotionFile> empty = read(kSmallHierarchy + "MOTION\nFrames: 0\nFrame Time: 0.01\n");
  ASSERT_TRUE(empty.ok()) << empty.error().message;
  EXPECT_EQ(empty->clip.frame_count, 0u);
  EXPECT_TRUE(empty->clip.rotations.empty());
  EXPECT_EQ(empty->skeleton.joint_count(), 2);

  const Result<MotionFile> compact =
      read(kSmallHierarchy + "MOTION\nFrames:1\nFrame Time:0.5\n0 0 0 0 0 0 0 0 0\n\n\n");
  ASSERT_TRUE(compact.ok()) << compact.error().message;
  EXPECT_EQ(compact->clip.frame_count, 1u);
  EXPECT_EQ(compact->clip.frame_time_s, 0.5);
}

TEST(BvhReader, AcceptsDepthAtTheLimit) {
  std::string text = "HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n";
  for (int d = 1; d <= motion::SkeletonLimits::kMaxDepth; ++d) {
    text += "JOINT j" + std::to_string(d) + "\n{\nOFFSET 0 1 0\n";
  }
  for (int d = 0; d <= motion::SkeletonLimits::kMaxDepth; ++d) text += "}\n";
  text += "\nMOTION\nFrames: 1\nFrame Time: 1\n5\n";
  const Result<MotionFile> file = read(text);
  ASSERT_TRUE(file.ok()) << file.error().message;
  EXPECT_EQ(file->skeleton.joint_count(), motion::SkeletonLimits::kMaxDepth + 1);
}

// --- what the reader rejects, and where it says so ------------------------------------------

TEST(BvhReader, RejectsEmptyAndBinaryFiles) {
  expect_rejected("", 1, 1, "empty file");
  expect_rejected(" \n\t\r\n  ", 3, 3, "empty file");
  expect_rejected(std::string("\x7f"
                              "ELF\x02\x01\x01\0\0\0",
                              10),
                  1, 1, "control byte 0x7f");
  expect_rejected(std::string("HIERARCHY\n\0\0\0\0", 14), 2, 1, "control byte 0x00");
  expect_rejected(std::string("\0\0\0\0", 4), 1, 1, "binary data");
  expect_rejected("hello world\n", 1, 1,
                  "expected 'HIERARCHY' at the start of a BVH file, found 'hello'");
}

TEST(BvhReader, RejectsMissingSections) {
  expect_rejected("ROOT Hips\n{\n}\n", 1, 1, "expected 'HIERARCHY'");
  expect_rejected("HIERARCHY\nMOTION\nFrames: 0\n", 2, 1, "MOTION before any ROOT");
  expect_rejected("HIERARCHY\n", 2, 1, "the HIERARCHY has no ROOT");
  expect_rejected(kSmallHierarchy, 16, 1, "missing MOTION section");
  expect_rejected(kSmallHierarchy + "MOTION\n", 17, 1,
                  "expected 'Frames:' after MOTION, found the end");
  expect_rejected(kSmallHierarchy + "MOTION\nFrame Time: 0.1\n", 17, 1,
                  "expected 'Frames:' after MOTION, found 'Frame'");
  expect_rejected(kSmallHierarchy + "MOTION\nFrames: 1\n", 18, 1, "expected 'Frame Time:'");
  expect_rejected(kSmallHierarchy + "MOTION\nFrames: 1\nFrame Rate: 3\n", 18, 7,
                  "expected 'Time:' after 'Frame'");
}

TEST(BvhReader, RejectsUnbalancedBraces) {
  // One '}' short: MOTION arrives while Hips is open.
  std::string text = kSmall;
  text.erase(text.find("}\nMOTION"), 2);
  expect_rejected(text, 15, 1, "MOTION inside joint 'Hips' (opened at line 3): missing '}'");
  // End of file inside a joint.
  expect_rejected("HIERARCHY\nROOT a\n{\n  OFFSET 0 0 0\n  JOINT b\n  {\n    OFFSET 1 0 0\n", 8, 1,
                  "end of file inside joint 'b' (opened at line 6): missing '}'");
  // One '}' too many.
  text = kSmall;
  text.insert(text.find("MOTION"), "}\n");
  expect_rejected(text, 16, 1, "unbalanced '}': no joint is open");
  // No '{' after a JOINT.
  expect_rejected("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nJOINT b\nOFFSET 1 0 0\n}\n}\n", 6, 1,
                  "expected '{' after JOINT 'b', found 'OFFSET'");
  expect_rejected("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nEnd Site\nOFFSET 1 0 0\n}\n}\n", 6, 1,
                  "expected '{' after End Site");
}

TEST(BvhReader, RejectsBadChannels) {
  std::string text = kSmall;
  text.replace(text.find("Zrotation Xrotation Yrotation"), 9, "Zrotaton");
  expect_rejected(text, 9, 14, "unknown channel name 'Zrotaton'");

  text = kSmall;
  text.replace(text.find("CHANNELS 3"), 10, "CHANNELS 2");
  expect_rejected(text, 9, 34, "CHANNELS says 2 channels but lists more");

  text = kSmall;
  text.replace(text.find("CHANNELS 3"), 10, "CHANNELS 4");
  expect_rejected(text, 9, 43, "CHANNELS says 4 channels but lists 3");

  text = kSmall;
  text.replace(text.find("CHANNELS 3"), 10, "CHANNELS 7");
  expect_rejected(text, 9, 12, "CHANNELS count '7' is more than the 6");

  text = kSmall;
  text.replace(text.find("CHANNELS 3"), 10, "CHANNELS -1");
  expect_rejected(text, 9, 12, "negative CHANNELS count '-1'");

  text = kSmall;
  text.replace(text.find("CHANNELS 3"), 10, "CHANNELS x");
  expect_rejected(text, 9, 12, "expected a CHANNELS count, found 'x'");

  text = kSmall;
  text.replace(text.find("Zrotation Xrotation Yrotation"), 29, "Zrotation Xrotation Zrotation");
  expect_rejected(text, 9, 34, "joint 'Spine' repeats the Z rotation axis");

  text = kSmall;
  text.replace(text.find("Xposition Yposition"), 19, "Xposition Xposition");
  expect_rejected(text, 5, 23, "joint 'Hips' lists channel Xposition twice");

  text = kSmall;
  text.insert(text.find("\t\tEnd Site"), "\t\tCHANNELS 1 Xrotation\n");
  expect_rejected(text, 10, 3, "second CHANNELS line in joint 'Spine'");
}

TEST(BvhReader, RejectsBadNames) {
  std::string text = kSmall;
  text.replace(text.find("JOINT Spine"), 11, "JOINT Hips");
  expect_rejected(text, 6, 8, "duplicate joint name 'Hips' (first at line 2)");

  text = kSmall;
  text.replace(text.find("JOINT Spine"), 11, std::string("JOINT Sp\0ne", 11));
  expect_rejected(text, 6, 10, "control byte 0x00 in joint name 'Sp\\x00ne'");

  text = kSmall;
  text.replace(text.find("JOINT Spine"), 11, "JOINT Sp\x01ne");
  expect_rejected(text, 6, 10, "control byte 0x01 in joint name");

  // Found by bvh_fuzz: "JOINT Sit {  {" named the joint "Sit {", which the writer's "JOINT Sit {"
  // then read as "Sit" and a brace.
  text = kSmall;
  text.replace(text.find("JOINT Spine"), 11, "JOINT Sp {  {");
  expect_rejected(text, 6, 11, "'{' in joint name 'Sp {'");
  text = kSmall;
  text.replace(text.find("JOINT Spine"), 11, "JOINT Sp}ne");
  expect_rejected(text, 6, 10, "'}' in joint name 'Sp}ne'");

  text = kSmall;
  text.replace(text.find("JOINT Spine"), 11, "JOINT   ");
  expect_rejected(text, 6, 2, "JOINT without a joint name");

  text = kSmall;
  text.replace(text.find("JOINT Spine"), 11, "JOINT " + std::string(257, 'n'));
  expect_rejected(text, 6, 8, "joint name is 257 bytes long, over the limit of 256");
}

TEST(BvhReader, RejectsBadOffsets) {
  std::string text = kSmall;
  text.replace(text.find("OFFSET 0 10 0"), 13, "OFFSET 0 10");
  expect_rejected(text, 8, 14, "OFFSET needs 3 numbers, found 2");

  text = kSmall;
  text.replace(text.find("OFFSET 0 10 0"), 13, "OFFSET 0 10 0 4");
  expect_rejected(text, 8, 17, "OFFSET has more than 3 numbers");

  text = kSmall;
  text.replace(text.find("OFFSET 0 10 0"), 13, "OFFSET 0 1.0.0 0");
  expect_rejected(text, 8, 12, "malformed number '1.0.0' for OFFSET value");

  text = kSmall;
  text.replace(text.find("OFFSET 0 10 0"), 13, "OFFSET 0 nan 0");
  expect_rejected(text, 8, 12, "OFFSET value 'nan' is not a finite number");

  text = kSmall;
  text.replace(text.find("OFFSET 0 10 0"), 13, "OFFSET 0 2e9 0");
  expect_rejected(text, 8, 12, "OFFSET value '2e9' is out of range");

  text = kSmall;
  text.replace(text.find("\t\tOFFSET 0 10 0\n"), 16, "");
  expect_rejected(text, 13, 2, "joint 'Spine' (opened at line 7) has no OFFSET");

  text = kSmall;
  text.insert(text.find("\t\t\tOFFSET 0 5 0"), "\t\t\tOFFSET 0 5 0\n");
  expect_rejected(text, 13, 4, "second OFFSET in the End Site of joint 'Spine'");

  text = kSmall;
  text.insert(text.find("\t\t\tOFFSET 0 5 0"), "\t\t\tCHANNELS 1 Xrotation\n");
  expect_rejected(text, 12, 4, "expected OFFSET or '}' in an End Site, found 'CHANNELS'");
}

TEST(BvhReader, RejectsBadStructure) {
  std::string text = kSmall;
  text.insert(text.find("MOTION"), "ROOT Other\n{\nOFFSET 0 0 0\n}\n");
  expect_rejected(text, 16, 1, "a second ROOT (the first is at line 2)");

  text = kSmall;
  text.insert(text.find("\t\tEnd Site"), "\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 1 0\n\t\t}\n");
  expect_rejected(text, 14, 3, "joint 'Spine' has a second End Site");

  text = kSmall;
  text.replace(text.find("End Site"), 8, "End Sight");
  expect_rejected(text, 10, 7, "expected 'Site' after 'End', found 'Sight'");

  text = kSmall;
  text.replace(text.find("\tJOINT Spine"), 12, "\tBONE Spine");
  expect_rejected(text, 6, 2, "expected OFFSET, CHANNELS, JOINT, End Site or '}', found 'BONE'");
}

TEST(BvhReader, RejectsTooDeepAndTooManyJoints) {
  std::string deep = "HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\n";
  for (int d = 1; d <= motion::SkeletonLimits::kMaxDepth + 1; ++d) {
    deep += "JOINT j" + std::to_string(d) + "\n{\nOFFSET 0 1 0\n";
  }
  // The joint at depth 257 is on line 2 + 3 * 257 + 2.
  expect_rejected(deep, 4 + 3 * motion::SkeletonLimits::kMaxDepth + 1, 1,
                  "hierarchy deeper than 256 levels");

  std::string wide = "HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\n";
  for (int j = 1; j <= motion::SkeletonLimits::kMaxJoints; ++j) {
    wide += "JOINT j" + std::to_string(j) + "\n{\nOFFSET 0 1 0\n}\n";
  }
  expect_rejected(wide, 5 + 4 * (motion::SkeletonLimits::kMaxJoints - 1), 1,
                  "more than 1024 joints");
}

TEST(BvhReader, RejectsBadFrameHeaders) {
  const std::string h = kSmallHierarchy + "MOTION\n";
  expect_rejected(h + "Frames: -3\nFrame Time: 0.1\n", 17, 9, "negative frame count '-3'");
  expect_rejected(h + "Frames: 10000001\nFrame Time: 0.1\n", 17, 9,
                  "frame count '10000001' is over the limit of 10000000");
  expect_rejected(h + "Frames: 99999999999999999999999\nFrame Time: 0.1\n", 17, 9,
                  "over the limit");
  expect_rejected(h + "Frames: 2.5\nFrame Time: 0.1\n", 17, 9,
                  "expected a frame count, found '2.5'");
  expect_rejected(h + "Frames: 2 3\nFrame Time: 0.1\n", 17, 11,
                  "expected the end of the 'Frames:' line");
  expect_rejected(h + "Frames:\nFrame Time: 0.1\n", 17, 8, "'Frames:' needs a frame count");
  expect_rejected(h + "Frames: 1\nFrame Time: 0\n0 0 0 0 0 0 0 0 0\n", 18, 13,
                  "frame time '0' must be positive");
  expect_rejected(h + "Frames: 1\nFrame Time: -0.1\n", 18, 13,
                  "frame time '-0.1' must be positive");
  expect_rejected(h + "Frames: 1\nFrame Time: inf\n", 18, 13,
                  "frame time 'inf' is not a finite number");
  expect_rejected(h + "Frames: 1\nFrame Time: nan\n", 18, 13, "not a finite number");
  expect_rejected(h + "Frames: 1\nFrame Time: 1e400\n", 18, 13, "out of range");
  expect_rejected(h + "Frames: 1\nFrame Time: 0.1s\n", 18, 13,
                  "malformed number '0.1s' for frame time");
}

TEST(BvhReader, RejectsFrameCountMismatches) {
  const std::string h = kSmallHierarchy + "MOTION\n";
  const std::string row = "0 0 0 0 0 0 0 0 0\n";
  expect_rejected(h + "Frames: 3\nFrame Time: 0.1\n" + row + row, 21, 1,
                  "expected 3 frames ('Frames:' on line 17), found 2 data lines");
  expect_rejected(h + "Frames: 1\nFrame Time: 0.1\n" + row + row, 20, 1,
                  "more data lines than the 1 frames that 'Frames:' (line 17) announces");
  expect_rejected(h + "Frames: 0\nFrame Time: 0.1\n" + row, 19, 1,
                  "more data lines than the 0 frames");
  // A count far beyond what the text can hold fails cleanly, without a matching allocation.
  expect_rejected(h + "Frames: 10000000\nFrame Time: 0.1\n" + row, 20, 1,
                  "expected 10000000 frames ('Frames:' on line 17), found 1 data lines");
}

TEST(BvhReader, RejectsBadDataLines) {
  const std::string h = kSmallHierarchy + "MOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0 0 0 0 0 0 0\n";
  expect_rejected(h + "0 0 0 0 0 0 0 0\n", 20, 16, "expected 9 values in frame 1, found 8");
  expect_rejected(h + "0 0 0 0 0 0 0 0 0 0 1\n", 20, 19, "expected 9 values in frame 1, found 11");
  expect_rejected(h + "0 0 0 nan 0 0 0 0 0\n", 20, 7, "channel value 'nan' is not a finite number");
  expect_rejected(h + "0 0 0 -inf 0 0 0 0 0\n", 20, 7, "not a finite number");
  expect_rejected(h + "0 0 0 1e10 0 0 0 0 0\n", 20, 7, "channel value '1e10' is out of range");
  expect_rejected(h + "0 0 0 -1000000001 0 0 0 0 0\n", 20, 7, "out of range");
  expect_rejected(h + "0 0 0 1e999 0 0 0 0 0\n", 20, 7, "out of range");
  expect_rejected(h + "0 0 0 1.2.3 0 0 0 0 0\n", 20, 7,
                  "malformed number '1.2.3' for channel value");
  expect_rejected(h + "0 0 0 1e 0 0 0 0 0\n", 20, 7, "malformed number '1e'");
  expect_rejected(h + "0 0 0 --1 0 0 0 0 0\n", 20, 7, "malformed number '--1'");
  expect_rejected(h + "0 0 0 +-1 0 0 0 0 0\n", 20, 7, "malformed number '+-1'");
  expect_rejected(h + "0 0 0 0x10 0 0 0 0 0\n", 20, 7, "malformed number '0x10'");
  expect_rejected(h + "0 0 0 1,5 0 0 0 0 0\n", 20, 7, "malformed number '1,5'");
  expect_rejected(h + "0 0 0 . 0 0 0 0 0\n", 20, 7, "malformed number '.'");
  expect_rejected(h + std::string("0 0 0 1\0 0 0 0 0 0\n", 19), 20, 8,
                  "unexpected control byte 0x00 (binary data?) in channel value");
  expect_rejected(h + "0 0 0 0 0 0 0 0 0\n0 0 0 0 0 0 0 0 0\n", 21, 1, "more data lines");
  // A tiny underflowing value is harmless: read as (about) zero.
  const Result<MotionFile> tiny = read(h + "1e-400 0 0 0 0 0 0 0 0\n");
  ASSERT_TRUE(tiny.ok()) << tiny.error().message;
  EXPECT_EQ(tiny->clip.frame_translations(1)[0].x(), 0.0);
}

TEST(BvhReader, RejectsFramesWithoutChannels) {
  expect_rejected("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\n}\nMOTION\nFrames: 5\nFrame Time: 1\n", 7, 9,
                  "Frames: says 5 but the hierarchy has no channels");
}

TEST(BvhReader, RejectsTooManyValues) {
  // 1024 joints x 6 channels x 10M frames is far over ReadLimits::kMaxValues; the check comes
  // before any allocation, so this is quick.
  std::string text = "HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\n";
  text += "CHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation\n";
  for (int j = 1; j < 200; ++j) {
    text += "JOINT j" + std::to_string(j) +
            "\n{\nOFFSET 0 1 0\nCHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation "
            "Zrotation\n}\n";
  }
  text += "}\nMOTION\nFrames: 9000000\nFrame Time: 0.1\n";
  const int frames_line = 5 + 5 * 199 + 3;
  expect_rejected(text, frames_line, 9, "9000000 frames of 1200 channels are 10800000000 values");
}

TEST(BvhReader, ReadFileErrorsNameThePath) {
  const Result<MotionFile> missing = read_bvh_file("/nonexistent/walk.bvh");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("/nonexistent/walk.bvh"), std::string::npos);

  test::TempDir dir;
  test::write_text(dir / "bad.bvh", "HIERARCHY\nROOT a\n{\n  OFFSET 0 0\n");
  const Result<MotionFile> bad = read_bvh_file((dir / "bad.bvh").string());
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message,
            (dir / "bad.bvh").string() + ":4:13: OFFSET needs 3 numbers, found 2");
}

// --- number parsing: the fast path must give exactly what std::from_chars gives --------------

// Prints read speed on a CMU fixture, in process CPU time so that other load on the machine
// matters less (no assertion: timing is not a test).
TEST(BvhReader, PrintsReadSpeed) {
  const Result<std::string> text = read_file_text(test::data_file("05_01.bvh").string());
  ASSERT_TRUE(text.ok()) << text.error().message;
  constexpr int kRepeats = 10;
  const std::clock_t start = std::clock();
  for (int i = 0; i < kRepeats; ++i) {
    const Result<MotionFile> file = read_bvh(*text, "05_01.bvh");
    ASSERT_TRUE(file.ok());
  }
  const double seconds = static_cast<double>(std::clock() - start) / CLOCKS_PER_SEC;
  std::printf("[ speed    ] read_bvh: %.0f MB/s on 05_01.bvh (CPU time)\n",
              static_cast<double>(text->size()) * kRepeats / seconds / 1e6);
}

}  // namespace
}  // namespace mocarc::io
