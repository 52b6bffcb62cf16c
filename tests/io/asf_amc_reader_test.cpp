#include "io/asf_amc_reader.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "io/bvh_reader.h"
#include "io/bvh_writer.h"
#include "motion/kinematics.h"
#include "support/test_support.h"

namespace mocarc::io {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

// --- An independent Acclaim model for the cross-checks ------------------------------------------
// A deliberately plain reader for well-formed files, and the Acclaim forward kinematics in its
// own local-frame form (rotation matrices built by hand, no quaternions):
//   W_root = C_root * M_root,  W_b = W_parent * C_parent^T * C_b * M_b,
//   start_b = end_parent (the root position for the root's children) + W_parent C_parent^T C_b t_b,
//   end_b = start_b + W_b * C_b^T * (direction_b * length_b).

Matrix3d axis_matrix(char axis, double a) {
  const double c = std::cos(a), s = std::sin(a);
  Matrix3d m;
  switch (axis) {
    case 'x':
      m << 1, 0, 0, 0, c, -s, 0, s, c;
      break;
    case 'y':
      m << c, 0, s, 0, 1, 0, -s, 0, c;
      break;
    default:
      m << c, -s, 0, s, c, 0, 0, 0, 1;
      break;
  }
  return m;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

struct RefBone {
  std::string name;
  double axis_angles[3] = {0, 0, 0};  // as written, about X, Y, Z
  std::string axis_order = "XYZ";
  Matrix3d axis = Matrix3d::Identity();
  Vector3d vector = Vector3d::Zero();  // direction * length
  std::vector<std::string> dofs;       // "rx", "tx", ...
  std::vector<std::string> children;
};

struct RefAsf {
  RefBone root;
  Vector3d root_position = Vector3d::Zero();
  std::map<std::string, RefBone> bones;
};

std::vector<std::vector<std::string>> significant_lines(const std::string& text) {
  std::vector<std::vector<std::string>> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::vector<std::string> tokens;
    std::string w;
    while (words >> w) tokens.push_back(w);
    if (!tokens.empty() && tokens[0][0] != '#') out.push_back(tokens);
  }
  return out;
}

// C from `axis`-style angles about X, Y, Z, the first letter's rotation applied first.
Matrix3d ordered_rotation(const double xyz[3], const std::string& order, double scale) {
  Matrix3d m = Matrix3d::Identity();
  for (char c : lower(order)) m = axis_matrix(c, xyz[c - 'x'] * scale) * m;
  return m;
}

RefAsf parse_reference_asf(const std::string& text) {
  RefAsf asf;
  asf.root.name = "root";
  double angle_scale = std::numbers::pi / 180;
  std::string section;
  RefBone bone;
  double length = 0;
  Vector3d direction = Vector3d::Zero();
  for (const auto& t : significant_lines(text)) {
    if (t[0][0] == ':') {
      section = t[0];
      continue;
    }
    if (section == ":units" && t[0] == "angle") {
      angle_scale = t[1] == "rad" ? 1.0 : std::numbers::pi / 180;
    } else if (section == ":root") {
      if (t[0] == "order") {
        for (std::size_t i = 1; i < t.size(); ++i) asf.root.dofs.push_back(lower(t[i]));
      } else if (t[0] == "axis") {
        asf.root.axis_order = t[1];
      } else if (t[0] == "position") {
        asf.root_position = Vector3d(std::stod(t[1]), std::stod(t[2]), std::stod(t[3]));
      } else if (t[0] == "orientation") {
        for (int a = 0; a < 3; ++a) asf.root.axis_angles[a] = std::stod(t[1 + a]);
      }
    } else if (section == ":bonedata") {
      if (t[0] == "begin") {
        bone = RefBone();
      } else if (t[0] == "name") {
        bone.name = t[1];
      } else if (t[0] == "direction") {
        direction = Vector3d(std::stod(t[1]), std::stod(t[2]), std::stod(t[3]));
      } else if (t[0] == "length") {
        length = std::stod(t[1]);
      } else if (t[0] == "axis") {
        for (int a = 0; a < 3; ++a) bone.axis_angles[a] = std::stod(t[1 + a]);
        bone.axis_order = t[4];
      } else if (t[0] == "dof") {
        for (std::size_t i = 1; i < t.size(); ++i) bone.dofs.push_back(t[i]);
      } else if (t[0] == "end") {
        bone.vector = direction * length;
        asf.bones[bone.name] = bone;
      }
    } else if (section == ":hierarchy" && t[0] != "begin" && t[0] != "end") {
      RefBone& parent = t[0] == "root" ? asf.root : asf.bones.at(t[0]);
      for (std::size_t i = 1; i < t.size(); ++i) parent.children.push_back(t[i]);
    }
  }
  asf.root.axis = ordered_rotation(asf.root.axis_angles, asf.root.axis_order, angle_scale);
  for (auto& [name, b] : asf.bones)
    b.axis = ordered_rotation(b.axis_angles, b.axis_order, angle_scale);
  return asf;
}

using AmcFrame = std::map<std::string, std::vector<double>>;

std::vector<AmcFrame> parse_reference_amc(const std::string& text, bool& radians) {
  std::vector<AmcFrame> frames;
  radians = false;
  for (const auto& t : significant_lines(text)) {
    if (t[0] == ":RADIANS") radians = true;
    if (t[0][0] == ':') continue;
    if (t.size() == 1 && std::isdigit(static_cast<unsigned char>(t[0][0]))) {
      frames.emplace_back();
      continue;
    }
    std::vector<double>& values = frames.back()[t[0]];
    for (std::size_t i = 1; i < t.size(); ++i) values.push_back(std::stod(t[i]));
  }
  return frames;
}

struct RefPose {
  std::map<std::string, Vector3d> start;  // joint positions by name ("root" included)
  std::map<std::string, Vector3d> end;    // bone ends
};

RefPose reference_pose(const RefAsf& asf, const AmcFrame& frame, double amc_angle_scale) {
  auto dof_motion = [&](const RefBone& b, Matrix3d& m, Vector3d& t, bool& moved) {
    m.setIdentity();
    t.setZero();
    moved = false;
    if (b.dofs.empty()) return;
    const std::vector<double>& v = frame.at(b.name);
    for (std::size_t i = 0; i < b.dofs.size(); ++i) {
      const char axis = b.dofs[i][1];
      if (b.dofs[i][0] == 'r') {
        m = axis_matrix(axis, v[i] * amc_angle_scale) * m;
      } else {
        t[axis - 'x'] = v[i];
        moved = true;
      }
    }
  };
  RefPose pose;
  Matrix3d m;
  Vector3d t;
  bool moved = false;
  dof_motion(asf.root, m, t, moved);
  Vector3d root_position = asf.root_position;
  for (std::size_t i = 0; i < asf.root.dofs.size(); ++i) {
    if (asf.root.dofs[i][0] == 't')
      root_position[asf.root.dofs[i][1] - 'x'] = t[asf.root.dofs[i][1] - 'x'];
  }
  pose.start["root"] = root_position;
  pose.end["root"] = root_position;
  struct Item {
    std::string name;
    const RefBone* parent;
    Matrix3d parent_world;
  };
  std::vector<Item> queue;
  const Matrix3d root_world = asf.root.axis * m;
  for (const std::string& c : asf.root.children) queue.push_back({c, &asf.root, root_world});
  for (std::size_t q = 0; q < queue.size(); ++q) {
    const Item item = queue[q];
    const RefBone& b = asf.bones.at(item.name);
    dof_motion(b, m, t, moved);
    const Matrix3d frame_of_axes = item.parent_world * item.parent->axis.transpose() * b.axis;
    const Matrix3d world = frame_of_axes * m;
    const Vector3d start = pose.end.at(item.parent->name) + frame_of_axes * t;
    pose.start[b.name] = start;
    pose.end[b.name] = start + world * b.axis.transpose() * b.vector;
    for (const std::string& c : b.children) queue.push_back({c, &b, world});
  }
  return pose;
}

// Largest distance between the reader's FK and the reference on the given frames.
double max_fk_difference(const MotionFile& file, const std::string& asf_text,
                         const std::string& amc_text, const std::vector<std::size_t>& frames) {
  const RefAsf asf = parse_reference_asf(asf_text);
  bool radians = false;
  const std::vector<AmcFrame> amc = parse_reference_amc(amc_text, radians);
  const double scale = radians ? 1.0 : std::numbers::pi / 180;
  const motion::ForwardKinematics fk(file.skeleton);
  std::vector<Vector3d> points(fk.point_count());
  double worst = 0.0;
  for (std::size_t f : frames) {
    fk.positions(file.clip, f, points.data());
    const RefPose pose = reference_pose(asf, amc.at(f), scale);
    const auto& joints = file.skeleton.joints;
    int end_site = 0;
    for (std::size_t j = 0; j < joints.size(); ++j) {
      worst = std::max(worst, (points[j] - pose.start.at(joints[j].name)).norm());
    }
    for (std::size_t j = 0; j < joints.size(); ++j) {
      if (!joints[j].end_site) continue;
      const Vector3d& p = points[joints.size() + end_site++];
      worst = std::max(worst, (p - pose.end.at(joints[j].name)).norm());
    }
  }
  return worst;
}

std::vector<std::size_t> every_frame(std::size_t n) {
  std::vector<std::size_t> frames(n);
  for (std::size_t f = 0; f < n; ++f) frames[f] = f;
  return frames;
}

std::size_t count_frame_number_lines(const std::string& amc_text) {
  std::size_t n = 0;
  for (const auto& t : significant_lines(amc_text)) {
    if (t.size() == 1 && t[0].find_first_not_of("0123456789") == std::string::npos) ++n;
  }
  return n;
}

// The global positions of every point of every frame, through a BVH text and back.
double max_bvh_round_trip_difference(const MotionFile& file) {
  const std::string bvh = write_bvh(file.skeleton, file.clip);
  Result<MotionFile> back = read_bvh(bvh, "round-trip.bvh");
  EXPECT_TRUE(back.ok()) << back.error().message;
  if (!back.ok()) return 1e300;
  EXPECT_EQ(back->clip.frame_count, file.clip.frame_count);
  EXPECT_EQ(back->skeleton.joint_count(), file.skeleton.joint_count());
  const auto a = motion::ForwardKinematics(file.skeleton).all_positions(file.clip);
  const auto b = motion::ForwardKinematics(back->skeleton).all_positions(back->clip);
  EXPECT_EQ(a.size(), b.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i)
    worst = std::max(worst, (a[i] - b[i]).norm());
  return worst;
}

struct TextPair {
  std::string asf, amc;
};

TextPair load_pair(const std::filesystem::path& asf, const std::filesystem::path& amc) {
  return {test::read_text(asf), test::read_text(amc)};
}

// --- Real files -----------------------------------------------------------------------------

TEST(AsfAmcReader, ReadsCmuSubject01) {
  MOCARC_SKIP_WITHOUT_CORPUS();
  const auto dir = test::corpus_dir() / "asf-amc";
  const TextPair text = load_pair(dir / "01.asf", dir / "01_01.amc");
  Result<MotionFile> file =
      read_asf_amc_files((dir / "01.asf").string(), (dir / "01_01.amc").string());
  ASSERT_TRUE(file.ok()) << file.error().message;
  EXPECT_EQ(file->format, "asf-amc");
  EXPECT_EQ(file->clip.frame_count, count_frame_number_lines(text.amc));
  EXPECT_EQ(file->clip.frame_count, 2751u);
  EXPECT_DOUBLE_EQ(file->clip.frame_time_s, 1.0 / 120);
  // 30 bones and the root; values per frame: the root's 6 and every bone's dofs, as in frame 1.
  const motion::Skeleton& s = file->skeleton;
  ASSERT_EQ(s.joint_count(), 31);
  const std::vector<AmcFrame> amc = [&] {
    bool radians = false;
    return parse_reference_amc(text.amc, radians);
  }();
  int values = 0;
  for (const auto& [name, v] : amc[0]) values += static_cast<int>(v.size());
  EXPECT_EQ(file->source_channel_count, values);
  EXPECT_EQ(file->source_channel_count, 62);

  EXPECT_EQ(s.joints[0].name, "root");
  using motion::ChannelType;
  EXPECT_EQ(s.joints[0].channels,
            (std::vector<ChannelType>{ChannelType::kXposition, ChannelType::kYposition,
                                      ChannelType::kZposition, ChannelType::kZrotation,
                                      ChannelType::kYrotation, ChannelType::kXrotation}));
  // Depth-first in hierarchy order; bones without dofs have no channels.
  EXPECT_EQ(s.joints[1].name, "lhipjoint");
  EXPECT_TRUE(s.joints[1].channels.empty());
  EXPECT_EQ(s.joints[2].name, "lfemur");
  EXPECT_EQ(s.joints[2].parent, 1);
  EXPECT_EQ(s.joints[6].name, "rhipjoint");
  EXPECT_EQ(s.joints[6].parent, 0);
  // A bone starts where its parent ends: lfemur's offset is lhipjoint's direction * length.
  EXPECT_TRUE(s.joints[2].offset.isApprox(Vector3d(0.566809, -0.746272, 0.349008) * 2.40479));
  EXPECT_TRUE(s.joints[1].offset.isZero());
  // ltibia has one dof (rx) but a tilted axis (0 0 20): it still gets three rotation channels.
  EXPECT_EQ(s.joints[3].name, "ltibia");
  EXPECT_EQ(s.joints[3].channels.size(), 3u);
  // Leaves carry an End Site at their own direction * length: ltoes 1.18966 along +Z.
  EXPECT_EQ(s.joints[5].name, "ltoes");
  ASSERT_TRUE(s.joints[5].end_site.has_value());
  EXPECT_NEAR(((*s.joints[5].end_site) - Vector3d(0, 0, 1.18966)).norm(), 0.0, 1e-9);
  EXPECT_EQ(s.point_count(), 31 + 7);  // toes, head, fingers and thumbs
  EXPECT_EQ(file->clip.translated_joints, std::vector<int>{0});
  // Frame 1 root position as the AMC writes it, no `length 0.45` scaling.
  EXPECT_TRUE(file->clip.frame_translations(0)[0].isApprox(Vector3d(9.37216, 17.8693, -17.3198)));
}

TEST(AsfAmcReader, CmuRootRotationComposesRzRyRx) {
  MOCARC_SKIP_WITHOUT_CORPUS();
  const auto dir = test::corpus_dir() / "asf-amc";
  Result<MotionFile> file =
      read_asf_amc_files((dir / "01.asf").string(), (dir / "01_01.amc").string());
  ASSERT_TRUE(file.ok()) << file.error().message;
  // Frame 1: root ... -2.01677 -7.59696 -3.23164 (RX RY RZ, degrees), root orientation 0 0 0.
  const double d = std::numbers::pi / 180;
  const Matrix3d expected = axis_matrix('z', -3.23164 * d) * axis_matrix('y', -7.59696 * d) *
                            axis_matrix('x', -2.01677 * d);
  const Matrix3d got = file->clip.frame_rotations(0)[0].toRotationMatrix();
  EXPECT_LT((got - expected).norm(), 1e-12);
}

TEST(AsfAmcReader, CmuMatchesAcclaimForwardKinematics) {
  MOCARC_SKIP_WITHOUT_CORPUS();
  const auto dir = test::corpus_dir() / "asf-amc";
  const TextPair text = load_pair(dir / "01.asf", dir / "01_01.amc");
  Result<MotionFile> file = read_asf_amc(text.asf, "01.asf", text.amc, "01_01.amc");
  ASSERT_TRUE(file.ok()) << file.error().message;
  const double worst =
      max_fk_difference(*file, text.asf, text.amc, every_frame(file->clip.frame_count));
  EXPECT_LT(worst, 1e-9);
}

TEST(AsfAmcReader, CmuExportsAsBvhWithTheSamePositions) {
  MOCARC_SKIP_WITHOUT_CORPUS();
  const auto dir = test::corpus_dir() / "asf-amc";
  Result<MotionFile> file =
      read_asf_amc_files((dir / "01.asf").string(), (dir / "01_01.amc").string());
  ASSERT_TRUE(file.ok()) << file.error().message;
  EXPECT_LT(max_bvh_round_trip_difference(*file), 1e-6);
}

// A third-party conversion of the same clip (fairmotion's BVH, 4 decimals, one extra rest frame
// first) agrees on the legs and the spine. It differs above the thorax because it starts the
// children of a bone with several children at that bone's start, not its end as Acclaim does.
TEST(AsfAmcReader, CmuAgreesWithFairmotionBvhBelowTheNeck) {
  MOCARC_SKIP_WITHOUT_CORPUS();
  const auto dir = test::corpus_dir() / "asf-amc";
  Result<MotionFile> asf =
      read_asf_amc_files((dir / "01.asf").string(), (dir / "01_01.amc").string());
  Result<MotionFile> bvh =
      read_bvh_file((test::corpus_dir() / "fixtures" / "cmu_01_01_fairmotion.bvh").string());
  ASSERT_TRUE(asf.ok() && bvh.ok());
  ASSERT_EQ(bvh->clip.frame_count, asf->clip.frame_count + 1);
  const int below_neck = asf->skeleton.find("lowerneck");
  ASSERT_EQ(below_neck, 14);
  ASSERT_EQ(bvh->skeleton.joints[below_neck - 1].name, "Spine1");
  const motion::ForwardKinematics fa(asf->skeleton), fb(bvh->skeleton);
  std::vector<Vector3d> pa(fa.point_count()), pb(fb.point_count());
  double worst = 0.0;
  for (std::size_t f = 0; f < asf->clip.frame_count; ++f) {
    fa.positions(asf->clip, f, pa.data());
    fb.positions(bvh->clip, f + 1, pb.data());
    for (int j = 0; j < below_neck; ++j) worst = std::max(worst, (pa[j] - pb[j]).norm());
  }
  EXPECT_LT(worst, 2e-3);
}

TEST(AsfAmcReader, ReadsHdm05WithLatin1CommentsAndWideExponents) {
  const TextPair text = load_pair(test::data_file("fixtures/hdm05_dg.asf"),
                                  test::data_file("fixtures/hdm05_dg_06-03_03_120.amc"));
  ASSERT_NE(text.amc.find('\xfc'), std::string::npos);  // the Latin-1 byte of "für"
  ASSERT_NE(text.asf.find("e-016"), std::string::npos);
  Result<MotionFile> file =
      read_asf_amc_files(test::data_file("fixtures/hdm05_dg.asf").string(),
                         test::data_file("fixtures/hdm05_dg_06-03_03_120.amc").string());
  ASSERT_TRUE(file.ok()) << file.error().message;
  EXPECT_EQ(file->clip.frame_count, count_frame_number_lines(text.amc));
  EXPECT_GT(file->clip.frame_count, 100u);
  EXPECT_EQ(file->skeleton.joint_count(), 31);
  EXPECT_EQ(file->source_channel_count, 62);
  const double worst =
      max_fk_difference(*file, text.asf, text.amc, every_frame(file->clip.frame_count));
  EXPECT_LT(worst, 1e-9);
  EXPECT_LT(max_bvh_round_trip_difference(*file), 1e-6);
}

// --- A synthetic pair that exercises what the real files leave alone ---------------------------
// CRLF, a Latin-1 comment, radians in the ASF and degrees in the AMC, a shuffled root order with
// a tilted root, axis orders other than XYZ, dof orders other than rx ry rz, translation dofs on
// a bone, a bone without dofs between others, limits across lines with inf and wide exponents.

std::string crlf(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '\n') out += '\r';
    out += c;
  }
  return out;
}

const char* const kSyntheticAsf = R"(# synthetic skeleton, caf)"
                                  "\xe9"
                                  R"( (Latin-1)
:version 1.10
:name synth
:units
  mass 1.0
  length 0.45
  angle rad
:documentation
  free text: with colons, (parens) and keywords: begin end
:root
  order RZ TX TY RX TZ RY
  axis ZYX
  position 1 2 3
  orientation 0.1 -0.2 0.3
:bonedata
  begin
    id 1
    name spine
    direction 0 1 0
    length 2.5
    axis 0.2 -0.4 0.6 ZXY
    dof rz rx ry
    limits (-inf inf) (-3.14 3.14)
           ( -1e+000 1.0E-000 )
  end
  begin
    id 2
    name slider
    direction 0.6 0 0.8
    length 1.25e+000
    axis 0.5 0 0 XYZ
    dof tx ty rx
    limits (-10 10)
           (-10 10)
           (-3 3)
  end
  begin
    id 3
    name arm
    direction 1 0 0
    length 1.5
    axis 0 0.7 0 YZX
    dof ry
  end
  begin
    name stub
    direction 0 0 1
    length 0.5
    axis 0 0 0 XYZ
  end
  begin
    name hand
    direction 1.2e-005 0 -1
    length 0.75
    axis -0.3 0.2 0.1 XZY
    dof rx rz
  end
:hierarchy
  begin
    root spine slider
    spine arm stub
    arm hand
  end
)";

std::string synthetic_amc(int frames) {
  std::ostringstream out;
  out.precision(17);
  out << "#!OML:ASF synthetic\n:FULLY-SPECIFIED\n:DEGREES\n";
  auto v = [](int f, int k) { return 170.0 * std::sin(0.37 * f + 1.3 * k); };
  for (int f = 0; f < frames; ++f) {
    out << f + 1 << "\n";
    out << "hand " << v(f, 1) << " " << v(f, 2) << "\n";
    out << "root " << v(f, 3) << " " << 0.1 * v(f, 4) << " " << 0.1 * v(f, 5) << " " << v(f, 6)
        << " " << 0.1 * v(f, 7) << " " << v(f, 8) << "\n";
    out << "slider " << 0.01 * v(f, 9) << " " << 0.01 * v(f, 10) << " " << v(f, 11) << "\n";
    out << "spine " << v(f, 12) << " " << v(f, 13) << " " << v(f, 14) << "\n";
    out << "arm " << v(f, 15) << "\n";
  }
  return out.str();
}

TEST(AsfAmcReader, SyntheticSkeletonLayout) {
  Result<MotionFile> file =
      read_asf_amc(crlf(kSyntheticAsf), "s.asf", crlf(synthetic_amc(3)), "s.amc");
  ASSERT_TRUE(file.ok()) << file.error().message;
  const motion::Skeleton& s = file->skeleton;
  std::vector<std::string> names;
  for (const auto& j : s.joints) names.push_back(j.name);
  EXPECT_EQ(names, (std::vector<std::string>{"root", "spine", "arm", "hand", "stub", "slider"}));
  EXPECT_EQ(file->source_channel_count, 15);
  EXPECT_EQ(file->clip.frame_count, 3u);
  using motion::ChannelType;
  using C = std::vector<ChannelType>;
  // Root: positions, then its rotation dofs (rz rx ry) reversed: R = Ry Rx Rz = M.
  EXPECT_EQ(s.joints[0].channels,
            (C{ChannelType::kXposition, ChannelType::kYposition, ChannelType::kZposition,
               ChannelType::kYrotation, ChannelType::kXrotation, ChannelType::kZrotation}));
  EXPECT_EQ(s.joints[1].channels,
            (C{ChannelType::kYrotation, ChannelType::kXrotation, ChannelType::kZrotation}));
  EXPECT_TRUE(s.joints[4].channels.empty());  // stub
  EXPECT_EQ(s.joints[5].channels,
            (C{ChannelType::kXposition, ChannelType::kYposition, ChannelType::kZposition,
               ChannelType::kZrotation, ChannelType::kYrotation, ChannelType::kXrotation}));
  EXPECT_EQ(file->clip.translated_joints, (std::vector<int>{0, 5}));
  EXPECT_TRUE(s.joints[0].offset.isApprox(Vector3d(1, 2, 3)));
  EXPECT_TRUE(s.joints[2].offset.isApprox(Vector3d(0, 2.5, 0)));  // arm starts at spine's end
  EXPECT_TRUE(s.joints[4].offset.isApprox(Vector3d(0, 2.5, 0)));  // so does stub
  EXPECT_TRUE(s.joints[5].offset.isZero());                       // slider starts at the root
  ASSERT_TRUE(s.joints[3].end_site && s.joints[4].end_site && s.joints[5].end_site);
  EXPECT_FALSE(s.joints[1].end_site.has_value());
  EXPECT_TRUE(s.joints[5].end_site->isApprox(Vector3d(0.75, 0, 1.0)));
  EXPECT_NEAR(((*s.joints[3].end_site) - Vector3d(0.75 * 1.2e-5, 0, -0.75)).norm(), 0.0, 1e-15);
}

TEST(AsfAmcReader, SyntheticMatchesAcclaimForwardKinematics) {
  const std::string asf = crlf(kSyntheticAsf), amc = crlf(synthetic_amc(40));
  Result<MotionFile> file = read_asf_amc(asf, "s.asf", amc, "s.amc");
  ASSERT_TRUE(file.ok()) << file.error().message;
  // The reference reads the ASF's radians for axes and the AMC's :DEGREES for values.
  EXPECT_LT(max_fk_difference(*file, asf, amc, every_frame(40)), 1e-12);
  EXPECT_LT(max_bvh_round_trip_difference(*file), 1e-6);
}

TEST(AsfAmcReader, AmcRadiansMarkerAndAsfUnitFallback) {
  const std::string asf = kSyntheticAsf;
  std::string amc = synthetic_amc(2);
  const std::size_t marker = amc.find(":DEGREES");
  // With :RADIANS the values are radians; without a marker the ASF's `angle rad` applies.
  std::string radians = amc, unmarked = amc;
  radians.replace(marker, 8, ":RADIANS");
  unmarked.replace(marker, 9, "");
  Result<MotionFile> a = read_asf_amc(asf, "s.asf", radians, "r.amc");
  Result<MotionFile> b = read_asf_amc(asf, "s.asf", unmarked, "u.amc");
  Result<MotionFile> degrees = read_asf_amc(asf, "s.asf", amc, "d.amc");
  ASSERT_TRUE(a.ok() && b.ok() && degrees.ok());
  EXPECT_LT(max_fk_difference(*a, asf, radians, every_frame(2)), 1e-12);
  for (std::size_t i = 0; i < a->clip.rotations.size(); ++i) {
    EXPECT_QUAT_NEAR(a->clip.rotations[i], b->clip.rotations[i], 1e-12);
  }
  EXPECT_GT(test::rotation_distance(a->clip.rotations[1], degrees->clip.rotations[1]), 0.1);
}

// --- Rejections ----------------------------------------------------------------------------
// A small valid pair; each case edits it and expects "FILE:LINE:COL: what".

const char* const kSmallAsf = R"(:version 1.10
:name test
:units
  mass 1.0
  length 1.0
  angle deg
:root
  order TX TY TZ RX RY RZ
  axis XYZ
  position 0 0 0
  orientation 0 0 0
:bonedata
  begin
    id 1
    name upper
    direction 0 1 0
    length 2
    axis 0 0 0 XYZ
    dof rx ry rz
    limits (-180 180)
           (-180 180)
           (-180 180)
  end
  begin
    id 2
    name lower
    direction 1 0 0
    length 1.5
    axis 0 0 30 XYZ
    dof rx
  end
:hierarchy
  begin
    root upper
    upper lower
  end
)";

const char* const kSmallAmc = R"(:FULLY-SPECIFIED
:DEGREES
1
root 0 1 2 3 4 5
upper 1 2 3
lower 4
2
root 0 1 2 3 4 5
upper 1 2 3
lower 4
)";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::string error_of(const std::string& asf, const std::string& amc) {
  Result<MotionFile> file = read_asf_amc(asf, "t.asf", amc, "t.amc");
  if (file.ok()) return "(accepted)";
  EXPECT_EQ(file.error().code, ErrorCode::kInvalidInput);
  return file.error().message;
}

TEST(AsfAmcReader, SmallPairIsValid) {
  Result<MotionFile> file = read_asf_amc(kSmallAsf, "t.asf", kSmallAmc, "t.amc");
  ASSERT_TRUE(file.ok()) << file.error().message;
  EXPECT_EQ(file->clip.frame_count, 2u);
  EXPECT_EQ(file->source_channel_count, 10);
}

TEST(AsfAmcReader, RejectsEmptyAndBinaryFiles) {
  EXPECT_EQ(error_of("", kSmallAmc), "t.asf:1:1: empty ASF file");
  EXPECT_EQ(error_of(" \r\n\n", kSmallAmc), "t.asf:1:1: empty ASF file");
  EXPECT_EQ(error_of(kSmallAsf, ""), "t.amc:1:1: empty AMC file");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "name test", std::string("na\0e test", 9)), kSmallAmc),
            "t.asf:2:4: binary data (a NUL byte) in an ASF file");
  EXPECT_EQ(error_of(kSmallAsf, std::string("\x7f"
                                            "ELF\x02\x01\x01\0\0",
                                            9)),
            "t.amc:1:8: binary data (a NUL byte) in an AMC file");
}

TEST(AsfAmcReader, RejectsMissingAndUnknownSections) {
  const std::string no_hierarchy =
      std::string(kSmallAsf).substr(0, std::string(kSmallAsf).find(":hierarchy"));
  EXPECT_EQ(error_of(no_hierarchy, kSmallAmc), "t.asf:31:1: ASF has no :hierarchy section");
  const std::string asf = kSmallAsf;
  const std::string no_root = asf.substr(0, asf.find(":root")) + asf.substr(asf.find(":bonedata"));
  EXPECT_EQ(error_of(no_root, kSmallAmc), "t.asf:31:1: ASF has no :root section");
  EXPECT_EQ(error_of(replaced(kSmallAsf, ":units", ":unitz"), kSmallAmc),
            "t.asf:3:1: unknown ASF section ':unitz'");
  EXPECT_EQ(error_of(replaced(kSmallAsf, ":root\n", ":units\n  angle rad\n:root\n"), kSmallAmc),
            "t.asf:7:1: duplicate section ':units'");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "  order TX TY TZ RX RY RZ\n", ""), kSmallAmc),
            "t.asf:7:1: :root has no 'order' (the layout of the root's AMC values)");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "angle deg", "angle grad"), kSmallAmc),
            "t.asf:6:9: unknown angle unit 'grad' (expected deg or rad)");
  EXPECT_EQ(error_of(std::string("hello\n") + kSmallAsf, kSmallAmc),
            "t.asf:1:1: expected a section keyword such as :bonedata, found 'hello'");
}

// One quoting rule for every reader (io/text/diagnostics.h): control bytes as \xNN, as the BVH
// reader shows them.
TEST(AsfAmcReader, ShowsControlBytesInATokenAsHex) {
  EXPECT_EQ(error_of(replaced(kSmallAsf, "  mass 1.0", "  ma\x01ss 1.0"), kSmallAmc),
            "t.asf:4:3: unknown keyword 'ma\\x01ss' in :units");
  EXPECT_EQ(error_of(kSmallAsf,
                     replaced(kSmallAmc, "upper 1 2 3\nlower 4\n2", "upper 1 2 3\nlo\x1bwer 4\n2")),
            "t.amc:6:1: unknown bone 'lo\\x1bwer'");
}

TEST(AsfAmcReader, RejectsBadBonedata) {
  EXPECT_EQ(error_of(replaced(kSmallAsf, "    length 1.5\n", "    length 1.5\n    colour red\n"),
                     kSmallAmc),
            "t.asf:29:5: unknown keyword 'colour' in :bonedata");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "name lower", "name upper"), kSmallAmc),
            "t.asf:26:10: duplicate bone name 'upper' (first at line 13)");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "    direction 1 0 0\n", ""), kSmallAmc),
            "t.asf:24:3: bone has no 'direction'");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "direction 1 0 0", "direction 1 0"), kSmallAmc),
            "t.asf:27:5: 'direction' expects 3 values, found 2");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "dof rx\n", "dof rx l\n"), kSmallAmc),
            "t.asf:30:12: dof 'l' (animated bone length) is not supported");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "dof rx\n", "dof rx rw\n"), kSmallAmc),
            "t.asf:30:12: unknown degree of freedom 'rw' (expected rx ry rz tx ty tz)");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "dof rx\n", "dof rx rx\n"), kSmallAmc),
            "t.asf:30:12: degree of freedom 'rx' is listed twice");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "           (-180 180)\n  end", "  end"), kSmallAmc),
            "t.asf:20:5: limits give 2 complete pairs for 3 degrees of freedom");
  EXPECT_EQ(
      error_of(replaced(kSmallAsf, "    dof rx\n", "    limits (0 1)\n    dof rx\n"), kSmallAmc),
      "t.asf:30:5: 'limits' before 'dof'");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "    dof rx\n  end\n", "    dof rx\n"), kSmallAmc),
            "t.asf:31:1: bone opened by 'begin' at line 24 is not closed by 'end'");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "axis 0 0 30 XYZ", "axis 0 0 30 XYX"), kSmallAmc),
            "t.asf:29:17: axis order 'XYX' is not a permutation of X, Y and Z");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "length 1.5", "length -1.5"), kSmallAmc),
            "t.asf:28:12: bone length is negative");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "name lower", "name root"), kSmallAmc),
            "t.asf:26:10: a bone cannot be named 'root'");
}

TEST(AsfAmcReader, RejectsBadNumbers) {
  EXPECT_EQ(error_of(replaced(kSmallAsf, "length 1.5", "length nan"), kSmallAmc),
            "t.asf:28:12: 'nan' is not a finite number");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "length 1.5", "length inf"), kSmallAmc),
            "t.asf:28:12: 'inf' is not a finite number");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "length 1.5", "length 1.5.2"), kSmallAmc),
            "t.asf:28:12: malformed number '1.5.2'");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "length 1.5", "length 1e999"), kSmallAmc),
            "t.asf:28:12: number '1e999' is out of range");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "direction 1 0 0", "direction 1 0 2e9"), kSmallAmc),
            "t.asf:27:19: value '2e9' is out of range (magnitude over 1000000000)");
  EXPECT_EQ(error_of(kSmallAsf, replaced(kSmallAmc, "upper 1 2 3", "upper 1 x2 3")),
            "t.amc:5:9: malformed number 'x2'");
  EXPECT_EQ(error_of(kSmallAsf, replaced(kSmallAmc, "lower 4", "lower NaN")),
            "t.amc:6:7: 'NaN' is not a finite number");
  EXPECT_EQ(error_of(kSmallAsf, replaced(kSmallAmc, "lower 4", "lower -1e10")),
            "t.amc:6:7: value '-1e10' is out of range (magnitude over 1000000000)");
  // Accepted forms: a leading '+', three-digit exponents.
  EXPECT_EQ(error_of(kSmallAsf, replaced(kSmallAmc, "lower 4", "lower +4.0e-005")), "(accepted)");
}

TEST(AsfAmcReader, RejectsBadHierarchy) {
  EXPECT_EQ(error_of(replaced(kSmallAsf, "upper lower", "upper ghost"), kSmallAmc),
            "t.asf:35:11: unknown bone 'ghost' in :hierarchy");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "upper lower", "ghost lower"), kSmallAmc),
            "t.asf:35:5: unknown bone 'ghost' in :hierarchy");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "    upper lower\n", ""), kSmallAmc),
            "t.asf:24:3: bone 'lower' is not placed in :hierarchy");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "root upper", "root upper lower"), kSmallAmc),
            "t.asf:35:11: bone 'lower' already has a parent (line 34)");
  // upper <-> lower: a cycle that never reaches the root.
  EXPECT_EQ(error_of(replaced(kSmallAsf, "root upper\n", "lower upper\n"), kSmallAmc),
            "t.asf:34:11: bone 'upper' is not connected to the root: its parents form a cycle");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "upper lower", "lower lower"), kSmallAmc),
            "t.asf:35:11: bone 'lower' is its own parent");
  EXPECT_EQ(error_of(replaced(kSmallAsf, "upper lower", "upper"), kSmallAmc),
            "t.asf:35:5: hierarchy line names 'upper' but no children");
  EXPECT_EQ(
      error_of(replaced(kSmallAsf, "    upper lower\n  end\n", "    upper lower\n"), kSmallAmc),
      "t.asf:35:1: :hierarchy is not closed by 'end'");
}

// A chain of `bones` bones below the root, with an AMC of one frame.
TextPair chain(int bones) {
  std::ostringstream asf, amc;
  asf << ":root\n  order TX TY TZ RX RY RZ\n  axis XYZ\n  position 0 0 0\n  orientation 0 0 0\n"
      << ":bonedata\n";
  for (int b = 0; b < bones; ++b) {
    asf << "  begin\n    name b" << b << "\n    direction 0 1 0\n    length 1\n    axis 0 0 0 XYZ\n"
        << "    dof rx\n  end\n";
  }
  asf << ":hierarchy\n  begin\n    root b0\n";
  for (int b = 1; b < bones; ++b) asf << "    b" << b - 1 << " b" << b << "\n";
  asf << "  end\n";
  amc << "1\nroot 0 0 0 0 0 0\n";
  for (int b = 0; b < bones; ++b) amc << "b" << b << " 1\n";
  return {asf.str(), amc.str()};
}

TEST(AsfAmcReader, EnforcesSkeletonCaps) {
  const TextPair ok = chain(motion::SkeletonLimits::kMaxDepth);
  EXPECT_EQ(error_of(ok.asf, ok.amc), "(accepted)");
  const TextPair deep = chain(motion::SkeletonLimits::kMaxDepth + 1);
  // The 257th bone is named on hierarchy line 6 + 7 * 257 + 3 + 256 = 2064.
  EXPECT_EQ(error_of(deep.asf, deep.amc), "t.asf:2064:10: hierarchy is deeper than the cap of 256");
  const TextPair many = chain(motion::SkeletonLimits::kMaxJoints);
  // The bone that would make the 1025th joint opens at line 6 + 7 * 1023 + 1.
  EXPECT_EQ(error_of(many.asf, many.amc), "t.asf:7168:3: more bones than the cap of 1023");
}

TEST(AsfAmcReader, RejectsBadAmcFrames) {
  EXPECT_EQ(
      error_of(kSmallAsf, replaced(kSmallAmc, "upper 1 2 3\nlower 4\n2", "upper 1 2\nlower 4\n2")),
      "t.amc:5:10: expected 3 values for bone 'upper', found 2");
  EXPECT_EQ(error_of(kSmallAsf, replaced(kSmallAmc, "lower 4\n2", "lower 4 5\n2")),
            "t.amc:6:9: expected 1 values for bone 'lower', found 2");
  EXPECT_EQ(error_of(kSmallAsf, replaced(kSmallAmc, "lower 4\n2", "ghost 4\n2")),
            "t.amc:6:1: unknown bone 'ghost'");
  EXPECT_EQ(error_of(kSmallAsf, replaced(kSmallAmc, "\n2\n", "\n3\n")),
            "t.amc:7:1: frame number 3 is out of sequence (expected 2)");
  EXPECT_EQ(error_of(kSmallAsf, replaced(kSmallAmc, "lower 4\n2", "2")),
            "t.amc:3:1: frame 1 has no values for bone 'lower'");
  EXPECT_EQ(error_of(kSmallAsf, replaced(kSmallAmc, "lower 4\n2", "lower 4\nupper 1 2 3\n2")),
            "t.amc:7:1: bone 'upper' appears twice in frame 1");
  EXPECT_EQ(error_of(kSmallAsf, ":FULLY-SPECIFIED\n:DEGREES\n"), "t.amc:2:1: AMC holds no frames");
  EXPECT_EQ(error_of(kSmallAsf, replaced(kSmallAmc, "1\nroot", "root")),
            "t.amc:3:1: expected a frame number before bone values, found 'root'");
  EXPECT_EQ(error_of(kSmallAsf, replaced(kSmallAmc, ":DEGREES", ":DEGREEZ")),
            "t.amc:2:1: unknown AMC keyword ':DEGREEZ'");
  EXPECT_EQ(error_of(kSmallAsf, replaced(kSmallAmc, "\n2\n", "\n99999999999999999999999\n")),
            "t.amc:7:1: frame number '99999999999999999999999' is out of range");
  // A bone that exists but has no dofs in the ASF cannot carry values.
  EXPECT_EQ(error_of(replaced(kSmallAsf, "    dof rx\n", ""), kSmallAmc),
            "t.amc:6:1: bone 'lower' has no degrees of freedom in the ASF");
}

TEST(AsfAmcReader, ReadsFilesAndReportsMissingOnes) {
  test::TempDir dir;
  test::write_text(dir / "a.asf", crlf(kSmallAsf));
  test::write_text(dir / "a.amc", kSmallAmc);
  Result<MotionFile> file = read_asf_amc_files((dir / "a.asf").string(), (dir / "a.amc").string());
  ASSERT_TRUE(file.ok()) << file.error().message;
  EXPECT_EQ(file->clip.frame_count, 2u);
  Result<MotionFile> missing =
      read_asf_amc_files((dir / "a.asf").string(), (dir / "b.amc").string());
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  // Messages name the file by the path given.
  test::write_text(dir / "bad.amc", "1\nroot 0 0\n");
  Result<MotionFile> bad = read_asf_amc_files((dir / "a.asf").string(), (dir / "bad.amc").string());
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message,
            (dir / "bad.amc").string() + ":2:9: expected 6 values for bone 'root', found 2");
}

// Every prefix and many single-byte corruptions of a valid pair: an error or a clip, never a
// crash (run under the sanitizers for the full effect).
TEST(AsfAmcReader, SurvivesTruncationAndCorruption) {
  const std::string asf = crlf(kSyntheticAsf), amc = synthetic_amc(4);
  int accepted = 0;
  for (std::size_t n = 0; n < asf.size(); ++n) {
    accepted += read_asf_amc(asf.substr(0, n), "s.asf", amc, "s.amc").ok() ? 1 : 0;
  }
  for (std::size_t n = 0; n < amc.size(); ++n) {
    accepted += read_asf_amc(asf, "s.asf", amc.substr(0, n), "s.amc").ok() ? 1 : 0;
  }
  const char kNoise[] = {'\0', '\n', ' ', '(', ')', ':', '#', '9', '-', 'e', '\xff'};
  unsigned state = 12345;
  for (int i = 0; i < 3000; ++i) {
    state = state * 1103515245u + 12345u;
    std::string a = asf, m = amc;
    std::string& target = (state >> 16) % 2 ? a : m;
    target[(state >> 8) % target.size()] = kNoise[(state >> 20) % sizeof(kNoise)];
    Result<MotionFile> file = read_asf_amc(a, "s.asf", m, "s.amc");
    if (file.ok()) {
      ++accepted;
      EXPECT_EQ(file->clip.rotations.size(), file->clip.frame_count * file->clip.joint_count);
    } else {
      EXPECT_EQ(file.error().message.rfind("s.a", 0), 0u) << file.error().message;
    }
  }
  EXPECT_GT(accepted, 0);
}

}  // namespace
}  // namespace mocarc::io
