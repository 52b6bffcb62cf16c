#include "service/unit_detection.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "io/asf_amc_reader.h"
#include "io/bvh_reader.h"
#include "service/units.h"
#include "support/test_support.h"

namespace mocarc::service {
namespace {

namespace fs = std::filesystem;
using C = motion::ChannelType;

// A standing human in centimetres, arms down: hips, two legs to the toes, a spine to the head,
// two arms to the hands. Joints and End Sites span 0 (toes) to `height_cm` (head's End Site).
motion::Skeleton human(double height_cm) {
  const double k = height_cm / 170.0;
  motion::Skeleton s;
  const std::vector<C> root = {C::kXposition, C::kYposition, C::kZposition,
                               C::kZrotation, C::kXrotation, C::kYrotation};
  const std::vector<C> turn = {C::kZrotation, C::kXrotation, C::kYrotation};
  s.joints.push_back({"Hips", -1, {0, 95 * k, 0}, root, std::nullopt});
  for (double side : {-1.0, 1.0}) {
    const int hip = static_cast<int>(s.joints.size());
    const std::string p = side < 0 ? "Left" : "Right";
    s.joints.push_back({p + "UpLeg", 0, {side * 9 * k, -5 * k, 0}, turn, std::nullopt});
    s.joints.push_back({p + "Leg", hip, {0, -45 * k, 0}, turn, std::nullopt});
    s.joints.push_back(
        {p + "Foot", hip + 1, {0, -42 * k, 0}, turn, Eigen::Vector3d(0, -3 * k, 14 * k)});
  }
  const int spine = static_cast<int>(s.joints.size());
  s.joints.push_back({"Spine", 0, {0, 20 * k, 0}, turn, std::nullopt});
  s.joints.push_back({"Neck", spine, {0, 30 * k, 0}, turn, std::nullopt});
  s.joints.push_back({"Head", spine + 1, {0, 10 * k, 0}, turn, Eigen::Vector3d(0, 15 * k, 0)});
  for (double side : {-1.0, 1.0}) {
    const int shoulder = static_cast<int>(s.joints.size());
    const std::string p = side < 0 ? "Left" : "Right";
    s.joints.push_back({p + "Arm", spine + 1, {side * 18 * k, -2 * k, 0}, turn, std::nullopt});
    s.joints.push_back({p + "ForeArm", shoulder, {0, -30 * k, 0}, turn, std::nullopt});
    s.joints.push_back(
        {p + "Hand", shoulder + 1, {0, -26 * k, 0}, turn, Eigen::Vector3d(0, -18 * k, 0)});
  }
  return s;
}

// `frames` frames of the skeleton walking forward in its rest pose (every translated joint at
// its rest offset).
motion::Clip walk(const motion::Skeleton& s, std::size_t frames) {
  motion::Clip clip;
  clip.frame_time_s = 1.0 / 30;
  clip.joint_count = s.joint_count();
  clip.translated_joints = s.translated_joints();
  clip.resize(frames);
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t k = 0; k < clip.translated_joints.size(); ++k) {
      clip.frame_translations(f)[k] = s.joints[clip.translated_joints[k]].offset;
    }
    clip.frame_translations(f)[0] += Eigen::Vector3d(0, 0, 3.0 * f);  // the root, joint 0
  }
  return clip;
}

motion::Skeleton scaled(motion::Skeleton s, double factor) {
  for (motion::Joint& j : s.joints) {
    j.offset *= factor;
    if (j.end_site) *j.end_site *= factor;
  }
  return s;
}

TEST(UnitDetection, SizeIsTheLargestExtentOfJointsAndEndSites) {
  const motion::Skeleton s = human(170);
  EXPECT_NEAR(skeleton_size(s, walk(s, 0)), 170.0, 1e-9);
  // Walking forward does not make the figure larger: each frame is measured on its own.
  EXPECT_NEAR(skeleton_size(s, walk(s, 200)), 170.0, 1e-9);
}

TEST(UnitDetection, ARootAtTheOriginWithTheHipsFarAwayIsLeftOut) {
  // As Bandai Namco's files: a root at the world origin, the hips its child where the capture
  // began (4.5 m away), every joint with six channels.
  motion::Skeleton s = human(170);
  for (motion::Joint& j : s.joints) {
    if (j.parent >= 0) ++j.parent;
  }
  s.joints[0].offset = Eigen::Vector3d(1, 94, -452);
  s.joints[0].parent = 0;
  s.joints.insert(s.joints.begin(), {"Root", -1, {0, 0, 0}, s.joints[0].channels, std::nullopt});
  ASSERT_TRUE(s.validate().ok()) << s.validate().error().message;
  EXPECT_NEAR(skeleton_size(s, walk(s, 10)), 170.0, 1e-9);
  EXPECT_EQ(detect_units(s, walk(s, 10)).unit, "cm");
}

TEST(UnitDetection, EveryUnitIsFoundForHumansOfEveryPlausibleHeight) {
  for (const char* unit : {"m", "cmu", "in", "cm", "mm"}) {
    for (double height_cm : {150.0, 170.0, 195.0}) {
      const motion::Skeleton s = scaled(human(height_cm), 1.0 / *centimetres_per_unit(unit));
      const UnitGuess guess = detect_units(s, walk(s, 40));
      EXPECT_EQ(guess.unit, unit) << height_cm << " cm in " << unit << ": size " << guess.size;
      EXPECT_NEAR(guess.size_cm, height_cm, 1e-6 * height_cm) << unit;
    }
  }
}

TEST(UnitDetection, AnImplausibleSizeDetectsNothingButNamesTheNearestUnit) {
  // 8 units: 8 m, 45 cm in CMU units, 20 cm in inches... no human.
  const UnitGuess small = units_for_size(8.0);
  EXPECT_EQ(small.unit, "");
  EXPECT_EQ(small.nearest, "cmu");
  EXPECT_NEAR(small.size_cm, 8.0 * *centimetres_per_unit("cmu"), 1e-9);
  EXPECT_EQ(units_for_size(500.0).unit, "");  // 5 m tall in cm, 50 cm in mm
  EXPECT_EQ(units_for_size(0.3).unit, "");    // 30 cm in metres
  EXPECT_EQ(units_for_size(0.0).unit, "");
  EXPECT_EQ(units_for_size(0.0).nearest, "");
  EXPECT_EQ(units_for_size(std::nan("")).unit, "");
  // The plausible range's ends, in the unit nearest to them.
  EXPECT_EQ(units_for_size(kPlausibleHumanCm[1]).unit, "cm");
  EXPECT_EQ(units_for_size(kPlausibleHumanCm[1] * 1.01).unit, "");
  EXPECT_EQ(units_for_size(kPlausibleHumanCm[0] / 100.0).unit, "m");
  EXPECT_EQ(units_for_size(kPlausibleHumanCm[0] / 100.0 * 0.99).unit, "");
}

TEST(UnitDetection, FirstFramesCountWhereTheRestPoseIsFolded) {
  // A skeleton whose rest offsets are all zero and whose joints carry their translations in
  // the frames (as some exporters write every joint with six channels).
  motion::Skeleton s = human(170);
  std::vector<Eigen::Vector3d> offsets;
  for (motion::Joint& j : s.joints) {
    offsets.push_back(j.offset);
    j.offset.setZero();
    if (j.channels.size() == 3) {
      j.channels.insert(j.channels.begin(), {C::kXposition, C::kYposition, C::kZposition});
    }
  }
  const motion::Skeleton standing = human(170);
  const std::size_t frames = 10;
  motion::Clip clip;
  clip.frame_time_s = 1.0 / 30;
  clip.joint_count = s.joint_count();
  clip.translated_joints = s.translated_joints();
  clip.resize(frames);
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t k = 0; k < clip.translated_joints.size(); ++k) {
      clip.frame_translations(f)[k] = offsets[clip.translated_joints[k]];
    }
  }
  // The rest pose only spans the End Sites' offsets (18 cm, the hand's); the frames the figure.
  const double size = skeleton_size(s, clip);
  EXPECT_NEAR(size, skeleton_size(standing, walk(standing, 1)), 1e-9);
  EXPECT_EQ(detect_units(s, clip).unit, "cm");
}

TEST(UnitDetection, OneOddFrameAmongTheFirstDoesNotDecide) {
  motion::Skeleton s = human(170);
  for (motion::Joint& j : s.joints) j.channels.insert(j.channels.begin(), {C::kXposition});
  s.joints[0].channels = {C::kXposition, C::kYposition, C::kZposition,
                          C::kZrotation, C::kXrotation, C::kYrotation};
  motion::Clip clip = walk(s, kSizeFrames);
  // Frame 3 has the head's translation a thousand times too long (a glitch in the source).
  const int head = s.find("Head");
  ASSERT_GE(head, 0);
  const auto& translated = clip.translated_joints;
  const auto slot = std::find(translated.begin(), translated.end(), head) - translated.begin();
  ASSERT_LT(static_cast<std::size_t>(slot), translated.size());
  clip.frame_translations(3)[slot] = Eigen::Vector3d(0, 10000, 0);
  EXPECT_EQ(detect_units(s, clip).unit, "cm");
}

// What each file of tests/data is in, from its provenance (tests/data/PROVENANCE.md): the CMU
// BVH conversion keeps the ASF's units; Bandai Namco's dataset is in centimetres; GAMES-105 and
// fairmotion's PFNN data are in metres; the bvh-python fixtures (Mixamo, mocapbank) in
// centimetres; DeepMotionEditing's rest pose is a CMU skeleton; HDM05's ASF has CMU's 0.45
// length unit. fairmotion's sinusoidal test file is 8 units of no human, and our alternating one 9.
const std::map<std::string, std::string>& expected_units() {
  static const std::map<std::string, std::string> units = {
      {"02_01.bvh", "cmu"},
      {"05_01.bvh", "cmu"},
      {"dataset-1_dash_normal_001.bvh", "cm"},
      {"dataset-1_walk_normal_002.bvh", "cm"},
      {"fixtures/games105_spaces_no_final_newline.bvh", "m"},
      {"fixtures/mixamo_colon_names.bvh", "cm"},
      {"fixtures/mocapbank_zxy_crlf.bvh", "cm"},
      {"fixtures/pfnn_hierarchy_crlf.bvh", "m"},
      {"fixtures/rest_one_frame.bvh", "cmu"},
      {"fixtures/sinusoidal.bvh", ""},
      {"fixtures/alternating.bvh", ""},
      {"fixtures/hdm05_dg_06-03_03_120.amc", "cmu"},
  };
  return units;
}

TEST(UnitDetection, EveryFileOfTheTestDataGetsItsKnownUnit) {
  int files = 0;
  for (const std::string folder : {"", "fixtures"}) {
    for (const auto& entry : fs::directory_iterator(test::data_dir() / folder)) {
      const std::string ext = entry.path().extension().string();
      if (ext != ".bvh" && ext != ".amc") continue;
      const std::string name =
          (folder.empty() ? "" : folder + "/") + entry.path().filename().string();
      const auto expected = expected_units().find(name);
      ASSERT_NE(expected, expected_units().end()) << name << ": add it to expected_units()";
      Result<io::MotionFile> motion =
          ext == ".bvh"
              ? io::read_bvh_file(entry.path().string())
              : io::read_asf_amc_files((test::data_dir() / "fixtures/hdm05_dg.asf").string(),
                                       entry.path().string());
      ASSERT_TRUE(motion.ok()) << motion.error().message;
      const UnitGuess guess = detect_units(motion->skeleton, motion->clip);
      EXPECT_EQ(guess.unit, expected->second) << name << ": size " << guess.size << " (nearest "
                                              << guess.nearest << ", " << guess.size_cm << " cm)";
      ++files;
    }
  }
  EXPECT_EQ(files, static_cast<int>(expected_units().size()));
}

TEST(UnitDetection, CorpusCollectionsGetTheirKnownUnits) {
  MOCARC_SKIP_WITHOUT_CORPUS();
  // The first files of each collection, as the brief describes them.
  for (const auto& [folder, unit] :
       std::map<std::string, std::string>{{"cmu", "cmu"}, {"bandai1", "cm"}, {"xia", "cmu"}}) {
    int checked = 0;
    for (const auto& entry : fs::recursive_directory_iterator(test::corpus_dir() / folder)) {
      if (entry.path().extension() != ".bvh") continue;
      auto motion = io::read_bvh_file(entry.path().string());
      ASSERT_TRUE(motion.ok()) << motion.error().message;
      const UnitGuess guess = detect_units(motion->skeleton, motion->clip);
      EXPECT_EQ(guess.unit, unit) << entry.path() << ": size " << guess.size << ", rest "
                                  << skeleton_size(motion->skeleton, motion::Clip{});
      if (++checked == 3) break;
    }
    EXPECT_EQ(checked, 3) << folder;
  }
}

}  // namespace
}  // namespace mocarc::service
