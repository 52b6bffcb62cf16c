#include "service/export.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "motion/kinematics.h"
#include "motion/pose_channels.h"

namespace mocarc::service {
namespace {

using motion::ChannelType;

// A root with position and rotation channels, and one child with a rotation and an End Site.
motion::Skeleton two_joints() {
  motion::Skeleton s;
  motion::Joint root;
  root.name = "Hips";
  root.channels = {ChannelType::kXposition, ChannelType::kYposition, ChannelType::kZposition,
                   ChannelType::kZrotation, ChannelType::kXrotation, ChannelType::kYrotation};
  motion::Joint child;
  child.name = "Spine \"1\"";  // a name that JSON must escape
  child.parent = 0;
  child.offset = Eigen::Vector3d(0.0, 10.25, 0.0);
  child.channels = {ChannelType::kZrotation, ChannelType::kXrotation, ChannelType::kYrotation};
  child.end_site = Eigen::Vector3d(0.0, 5.0, 0.0);
  s.joints = {root, child};
  return s;
}

std::string render(ExportFormat format, const motion::Skeleton& s, const motion::Clip& clip,
                   std::int64_t first) {
  std::ostringstream out;
  write_export(out, format, s, clip, first);
  return out.str();
}

TEST(Export, JsonHoldsChannelsAndPositionsWithSixDecimals) {
  const motion::Skeleton s = two_joints();
  const std::vector<double> rows = {1.5,  -0.0000001, 2.0, 30.0, 0.1234567, -45.0,
                                    10.0, 0,          0,   1.25, 2,         3.0000004,
                                    0,    0,          0,   0,    0,         90.0};
  const motion::Clip clip = motion::clip_from_rows(s, 1.0 / 120, rows, 2);
  const std::string text = render(ExportFormat::kJson, s, clip, 40);
  const auto doc = nlohmann::json::parse(text);
  EXPECT_EQ(doc["first_frame"], 40);
  EXPECT_EQ(doc["frame_count"], 2);
  EXPECT_EQ(doc["frame_time_s"].get<double>(), 1.0 / 120);  // exact
  ASSERT_EQ(doc["frames"].size(), 2u);
  EXPECT_EQ(doc["frames"][1]["index"], 41);
  const motion::PoseChannels channels(s);
  const std::vector<double> expected = channels.all_rows(clip);
  const motion::ForwardKinematics fk(s);
  std::vector<Eigen::Vector3d> points(fk.point_count());
  for (std::size_t f = 0; f < 2; ++f) {
    const auto& frame = doc["frames"][f];
    ASSERT_EQ(frame["channels"].size(), 9u);
    for (int c = 0; c < 9; ++c) {
      EXPECT_NEAR(frame["channels"][c].get<double>(), expected[f * 9 + c], 5e-7) << f << " " << c;
    }
    fk.positions(clip, f, points.data());
    ASSERT_EQ(frame["positions"].size(), points.size());
    for (std::size_t p = 0; p < points.size(); ++p) {
      for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(frame["positions"][p][a].get<double>(), points[p][a], 5e-7);
      }
    }
  }
  // Six decimals at most, trailing zeros dropped, no "-0".
  EXPECT_NE(text.find("\"channels\":[1.5,0,2,"), std::string::npos) << text.substr(0, 200);
  EXPECT_EQ(text.find("-0,"), std::string::npos);
  EXPECT_EQ(text.find("0.1234567"), std::string::npos);
  EXPECT_NE(text.find("0.123457"), std::string::npos);
  const auto& joints = doc["skeleton"]["joints"];
  ASSERT_EQ(joints.size(), 2u);
  EXPECT_EQ(joints[1]["name"], "Spine \"1\"");
  EXPECT_EQ(joints[1]["parent"], 0);
  EXPECT_EQ(joints[1]["offset"][1].get<double>(), 10.25);
  EXPECT_EQ(joints[1]["end_site"][1].get<double>(), 5.0);
  EXPECT_FALSE(joints[0].contains("end_site"));
  EXPECT_EQ(joints[0]["channels"][3], "Zrotation");
  EXPECT_EQ(text.back(), '\n');
}

TEST(Export, JsonWritesNonFiniteValuesAsNull) {
  const motion::Skeleton s = two_joints();
  std::vector<double> rows(9, 0.0);
  rows[0] = std::nan("");
  const motion::Clip clip = motion::clip_from_rows(s, 1.0 / 30, rows, 1);
  const auto doc = nlohmann::json::parse(render(ExportFormat::kJson, s, clip, 0));
  EXPECT_TRUE(doc["frames"][0]["channels"][0].is_null());
}

TEST(Export, CsvHasSixDecimalsWithin5e7AndLongRangesComeWhole) {
  const motion::Skeleton s = two_joints();
  const std::size_t frames = 5000;  // several flushes of the text buffer
  std::vector<double> rows(frames * 9);
  for (std::size_t i = 0; i < rows.size(); ++i) rows[i] = std::sin(0.001 * i) * 10.0;
  const motion::Clip clip = motion::clip_from_rows(s, 1.0 / 120, rows, frames);
  const std::string csv = render(ExportFormat::kCsv, s, clip, 7);
  EXPECT_EQ(csv.rfind("frame,Hips.Xposition,Hips.Yposition,Hips.Zposition,Hips.Zrotation", 0), 0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), static_cast<long>(frames + 1));
  const std::size_t last = csv.rfind('\n', csv.size() - 2);
  EXPECT_EQ(csv.substr(last + 1, 5), "5006,");
  // Each value is the clip's channel value to 6 decimals: within 5e-7, and no more digits.
  const std::vector<double> expected = motion::PoseChannels(s).all_rows(clip);
  std::istringstream text(csv);
  std::string line;
  std::getline(text, line);  // the header
  std::size_t checked = 0;
  for (std::size_t f = 0; std::getline(text, line); ++f) {
    std::istringstream cells(line);
    std::string cell;
    std::getline(cells, cell, ',');
    EXPECT_EQ(cell, std::to_string(7 + f));
    for (std::size_t c = 0; std::getline(cells, cell, ','); ++c, ++checked) {
      const std::size_t point = cell.find('.');
      if (point != std::string::npos) {
        EXPECT_LE(cell.size() - point - 1, 6u) << cell;
      }
      ASSERT_LT(f * 9 + c, expected.size());
      EXPECT_NEAR(std::stod(cell), expected[f * 9 + c], 5e-7 + 1e-12) << f << " " << c;
    }
  }
  EXPECT_EQ(checked, expected.size());
  const auto doc = nlohmann::json::parse(render(ExportFormat::kJson, s, clip, 0));
  EXPECT_EQ(doc["frames"].size(), frames);
}

}  // namespace
}  // namespace mocarc::service
