#include "search/body_roles.h"

#include <gtest/gtest.h>

#include <map>

#include "io/asf_amc_reader.h"
#include "io/bvh_reader.h"
#include "support/synthetic_motion.h"
#include "support/test_support.h"

namespace mocarc::search {
namespace {

std::map<std::string, std::string> role_names(const motion::Skeleton& s, const RoleMap& m) {
  std::map<std::string, std::string> out;
  for (int r = 0; r < kRoleCount; ++r)
    out[std::string(role_name(static_cast<Role>(r)))] = s.joints[m.joint[r]].name;
  return out;
}

motion::Skeleton named(const std::vector<std::string>& names) {
  motion::Skeleton s;
  for (std::size_t i = 0; i < names.size(); ++i)
    s.joints.push_back({names[i], i == 0 ? -1 : 0, {0, 1, 0}, {}, std::nullopt});
  return s;
}

struct Expected {
  std::string file;
  std::map<std::string, std::string> roles;
};

TEST(BodyRoles, MapsEverySkeletonOfTheTestData) {
  const std::map<std::string, std::string> cmu = {
      {"root", "Hips"},          {"head", "Head"},
      {"left_hand", "LeftHand"}, {"right_hand", "RightHand"},
      {"left_foot", "LeftFoot"}, {"right_foot", "RightFoot"}};
  const std::map<std::string, std::string> bandai = {
      {"root", "Hips"},         {"head", "Head"},        {"left_hand", "Hand_L"},
      {"right_hand", "Hand_R"}, {"left_foot", "Foot_L"}, {"right_foot", "Foot_R"}};
  const std::vector<Expected> files = {
      {"02_01.bvh", cmu},
      {"05_01.bvh", cmu},
      {"dataset-1_dash_normal_001.bvh", bandai},
      {"dataset-1_walk_normal_002.bvh", bandai},
      {"fixtures/pfnn_hierarchy_crlf.bvh", cmu},
      {"fixtures/rest_one_frame.bvh", cmu},
      {"fixtures/games105_spaces_no_final_newline.bvh",
       {{"root", "RootJoint"},
        {"head", "torso_head"},
        {"left_hand", "lWrist"},
        {"right_hand", "rWrist"},
        {"left_foot", "lAnkle"},
        {"right_foot", "rAnkle"}}},
      {"fixtures/mixamo_colon_names.bvh",
       {{"root", "mixamorig:Hips"},
        {"head", "mixamorig:Head"},
        {"left_hand", "mixamorig:LeftHand"},
        {"right_hand", "mixamorig:RightHand"},
        {"left_foot", "mixamorig:LeftFoot"},
        {"right_foot", "mixamorig:RightFoot"}}},
      {"fixtures/mocapbank_zxy_crlf.bvh",
       {{"root", "Hips"},
        {"head", "Head"},
        {"left_hand", "LeftWrist"},
        {"right_hand", "RightWrist"},
        {"left_foot", "LeftAnkle"},
        {"right_foot", "RightAnkle"}}},
  };
  for (const Expected& e : files) {
    SCOPED_TRACE(e.file);
    auto file = io::read_bvh_file(test::data_file(e.file).string());
    ASSERT_TRUE(file) << file.error().message;
    auto roles = find_roles(file->skeleton);
    ASSERT_TRUE(roles) << roles.error().message;
    EXPECT_EQ(role_names(file->skeleton, *roles), e.roles);
  }
}

TEST(BodyRoles, MapsTheHdm05AsfSkeleton) {
  const std::string asf = test::read_text(test::data_file("fixtures/hdm05_dg.asf"));
  const std::string amc = test::read_text(test::data_file("fixtures/hdm05_dg_06-03_03_120.amc"));
  auto file = io::read_asf_amc(asf, "hdm05_dg.asf", amc, "hdm05_dg_06-03_03_120.amc");
  ASSERT_TRUE(file) << file.error().message;
  auto roles = find_roles(file->skeleton);
  ASSERT_TRUE(roles) << roles.error().message;
  const auto names = role_names(file->skeleton, *roles);
  EXPECT_EQ(names.at("head"), "head");
  EXPECT_EQ(names.at("left_hand"), "lhand");  // a hand before a wrist
  EXPECT_EQ(names.at("right_hand"), "rhand");
  EXPECT_EQ(names.at("left_foot"), "lfoot");
  EXPECT_EQ(names.at("right_foot"), "rfoot");
  EXPECT_EQ(names.at("root"), "root");
}

TEST(BodyRoles, MapsLowerCaseNamesWithTheSideInTheWord) {
  const auto s =
      named({"hips", "spine", "head", "lefthand", "righthand", "left_foot", "right_foot"});
  auto roles = find_roles(s);
  ASSERT_TRUE(roles) << roles.error().message;
  EXPECT_EQ(role_names(s, *roles),
            (std::map<std::string, std::string>{{"root", "hips"},
                                                {"head", "head"},
                                                {"left_hand", "lefthand"},
                                                {"right_hand", "righthand"},
                                                {"left_foot", "left_foot"},
                                                {"right_foot", "right_foot"}}));
}

TEST(BodyRoles, ASkeletonWithoutRolesSaysWhichAreMissing) {
  for (const char* name : {"fixtures/sinusoidal.bvh", "fixtures/alternating.bvh"}) {
    auto file = io::read_bvh_file(test::data_file(name).string());
    ASSERT_TRUE(file) << file.error().message;
    auto roles = find_roles(file->skeleton);
    ASSERT_FALSE(roles) << name;
    EXPECT_EQ(roles.error().code, ErrorCode::kInvalidInput);
    EXPECT_NE(roles.error().message.find("head: no joint named Head"), std::string::npos)
        << roles.error().message;
    EXPECT_NE(roles.error().message.find("left_hand"), std::string::npos) << name;
  }
}

TEST(BodyRoles, AMappingFileOverridesTheTable) {
  auto file = io::read_bvh_file(test::data_file("fixtures/sinusoidal.bvh").string());
  ASSERT_TRUE(file) << file.error().message;
  auto overrides = parse_role_overrides(
      "# sinusoidal.bvh\nroot = base\nhead = child3\nleft_hand = nowhere\nleft_hand = child1\n"
      "right_hand = child2\nleft_foot = child1   # a comment\nright_foot = child2\n",
      "roles.txt");
  ASSERT_TRUE(overrides) << overrides.error().message;
  auto roles = find_roles(file->skeleton, *overrides);
  ASSERT_TRUE(roles) << roles.error().message;
  const auto names = role_names(file->skeleton, *roles);
  EXPECT_EQ(names.at("head"), "child3");
  EXPECT_EQ(names.at("left_hand"), "child1");  // the first joint the skeleton has
  // An override wins over the table; roles it does not name keep the table's joints.
  const auto humanoid = test::synthetic_humanoid();
  auto partial = parse_role_overrides("left_hand = LeftForeArm\n", "roles.txt");
  ASSERT_TRUE(partial);
  auto mixed = find_roles(humanoid, *partial);
  ASSERT_TRUE(mixed);
  EXPECT_EQ(role_names(humanoid, *mixed).at("left_hand"), "LeftForeArm");
  EXPECT_EQ(role_names(humanoid, *mixed).at("right_hand"), "RightHand");
}

TEST(BodyRoles, AMalformedMappingFileSaysWhere) {
  auto unknown = parse_role_overrides("root = Hips\nhand = LeftHand\n", "roles.txt");
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("roles.txt:2:1: unknown role 'hand'"), std::string::npos)
      << unknown.error().message;
  auto no_equals = parse_role_overrides("\n\nroot Hips\n", "roles.txt");
  ASSERT_FALSE(no_equals);
  EXPECT_NE(no_equals.error().message.find("roles.txt:3:1:"), std::string::npos);
}

}  // namespace
}  // namespace mocarc::search
