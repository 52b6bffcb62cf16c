#include "codec/pose_model.h"

#include <gtest/gtest.h>

#include <random>

#include "core/blob.h"
#include "core/hash.h"
#include "io/bvh_reader.h"
#include "math/so3.h"
#include "support/test_support.h"

namespace mocarc::codec {
namespace {

QuantisedPoseModel model_of(const std::string& file, int components) {
  auto m = io::read_bvh_file(test::data_file(file).string());
  EXPECT_TRUE(m.ok());
  std::vector<int> governed;
  for (int j = 1; j < m->skeleton.joint_count(); ++j) {
    if (m->skeleton.rotation_order(j).count > 0) governed.push_back(j);
  }
  math::PgaSettings settings;
  settings.max_components = components;
  auto pga = math::build_pga(m->clip.rotations.data(), m->clip.frame_count,
                             m->skeleton.joint_count(), governed, settings);
  EXPECT_TRUE(pga.ok());
  return quantise(*pga);
}

TEST(PoseModel, BlobRoundTripsAndDequantisesAlike) {
  const QuantisedPoseModel q = model_of("02_01.bvh", 6);
  const Bytes blob = write_pose_model(q);
  auto back = read_pose_model(blob, "model");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->mean_rotvec, q.mean_rotvec);
  EXPECT_EQ(back->direction_symbols, q.direction_symbols);
  EXPECT_EQ(back->variances, q.variances);
  EXPECT_EQ(back->truncated(2).component_count(), 2);
  auto shared = make_shared_pose_model(blob, "topology");
  ASSERT_TRUE(shared.ok());
  EXPECT_EQ((*shared)->content_hash, content_hash_hex(blob));
}

TEST(PoseModel, TheMeanIsStoredOnItsGridWithinHalfAStep) {
  auto m = io::read_bvh_file(test::data_file("02_01.bvh").string());
  ASSERT_TRUE(m.ok());
  std::vector<int> governed;
  for (int j = 1; j < m->skeleton.joint_count(); ++j) {
    if (m->skeleton.rotation_order(j).count > 0) governed.push_back(j);
  }
  math::PgaSettings settings;
  settings.max_components = 4;
  auto pga = math::build_pga(m->clip.rotations.data(), m->clip.frame_count,
                             m->skeleton.joint_count(), governed, settings);
  ASSERT_TRUE(pga.ok());
  const QuantisedPoseModel q = quantise(*pga);
  ASSERT_EQ(q.mean_rotvec.size(), 3 * governed.size());
  for (std::size_t i = 0; i < q.mean_rotvec.size(); ++i) {
    const double symbol = q.mean_rotvec[i] / kMeanStep;
    EXPECT_EQ(symbol, std::nearbyint(symbol)) << i;
    const double exact = math::so3_log(pga->mean[i / 3])[static_cast<int>(i % 3)];
    EXPECT_LE(std::abs(q.mean_rotvec[i] - exact), 0.5 * kMeanStep + 1e-9) << i;
  }
  auto back = read_pose_model(write_pose_model(q), "model");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->mean_rotvec, q.mean_rotvec);
}

TEST(PoseModel, CorruptOrTruncatedBlobsAreRejected) {
  const Bytes blob = write_pose_model(model_of("02_01.bvh", 3));
  for (std::size_t n = 0; n < blob.size(); n += 7) {
    Bytes cut(blob.begin(), blob.begin() + n);
    auto r = read_pose_model(cut, "model");
    ASSERT_FALSE(r.ok()) << n;
    EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
  }
  Bytes flipped = blob;
  flipped[blob.size() / 2] ^= 1;
  auto r = read_pose_model(flipped, "model");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("model"), std::string::npos) << r.error().message;
}

// Only the current version is read: a blob stamped with an older one is refused, not parsed.
TEST(PoseModel, ABlobOfAnUnreleasedVersionIsRefused) {
  const Bytes blob = write_pose_model(model_of("02_01.bvh", 3));
  auto opened = open_blob(blob, BlobKind::kPoseModel, kPoseModelFormatVersion, "model");
  ASSERT_TRUE(opened.ok());
  ASSERT_EQ(opened->format_version, kPoseModelFormatVersion);
  const Bytes old = frame_blob(BlobKind::kPoseModel, kPoseModelFormatVersion - 1, opened->payload);
  auto r = read_pose_model(old, "model");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(r.error().message.find("model: written by an unreleased mocarc format 1"),
            std::string::npos)
      << r.error().message;
}

// Hostile payloads under a good checksum (a framing that passes): every parse is a model or a
// corrupt error naming the model, and a parsed model is one the reader's caps allow.
TEST(PoseModel, ParserSurvivesMutatedPayloadsUnderAGoodChecksum) {
  const Bytes blob = write_pose_model(model_of("02_01.bvh", 3));
  auto opened = open_blob(blob, BlobKind::kPoseModel, kPoseModelFormatVersion, "model");
  ASSERT_TRUE(opened.ok());
  const Bytes payload(opened->payload.begin(), opened->payload.end());
  std::mt19937 rng(11);
  int refused = 0;
  for (int trial = 0; trial < 400; ++trial) {
    Bytes bad = payload;
    test::mutate_bytes(bad, rng);
    auto r =
        read_pose_model(frame_blob(BlobKind::kPoseModel, kPoseModelFormatVersion, bad), "model");
    if (r.ok()) {
      EXPECT_EQ(r->mean_rotvec.size() * r->component_count(), r->direction_symbols.size());
      for (float v : r->mean_rotvec) EXPECT_LE(std::abs(v), 4.0f);
    } else {
      EXPECT_EQ(r.error().code, ErrorCode::kCorrupt) << r.error().message;
      EXPECT_NE(r.error().message.find("model"), std::string::npos) << r.error().message;
      ++refused;
    }
  }
  EXPECT_GT(refused, 200);  // most mutations break the layout
}

TEST(PoseModel, TopologyIgnoresOffsetsButNotNamesOrChannels) {
  auto m = io::read_bvh_file(test::data_file("02_01.bvh").string());
  ASSERT_TRUE(m.ok());
  motion::Skeleton taller = m->skeleton;
  taller.joints[3].offset *= 1.2;
  EXPECT_EQ(topology_hash(taller), topology_hash(m->skeleton));
  motion::Skeleton renamed = m->skeleton;
  renamed.joints[3].name += "_x";
  EXPECT_NE(topology_hash(renamed), topology_hash(m->skeleton));
  motion::Skeleton fewer = m->skeleton;
  fewer.joints[3].channels.pop_back();
  EXPECT_NE(topology_hash(fewer), topology_hash(m->skeleton));
}

}  // namespace
}  // namespace mocarc::codec
