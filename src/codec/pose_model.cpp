#include "codec/pose_model.h"

#include <cmath>
#include <string>

#include "codec/symbol_coding.h"
#include "core/blob.h"
#include "core/hash.h"
#include "math/so3.h"

namespace mocarc::codec {

namespace {

constexpr int kMaxModelJoints = 1024;
constexpr int kMaxModelComponents = 64;

}  // namespace

QuantisedPoseModel QuantisedPoseModel::truncated(int k) const {
  QuantisedPoseModel out = *this;
  const std::size_t dims = mean_rotvec.size();
  out.direction_symbols.resize(dims * static_cast<std::size_t>(k));
  out.variances.resize(k);
  return out;
}

math::PgaModel QuantisedPoseModel::dequantise(const std::vector<int>& governed) const {
  const int n = static_cast<int>(governed.size());
  const int k = component_count();
  math::PgaModel m;
  m.joints = governed;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d v(mean_rotvec[3 * i], mean_rotvec[3 * i + 1], mean_rotvec[3 * i + 2]);
    m.mean.push_back(math::so3_exp(v));
  }
  m.directions.resize(3 * n, k);
  for (int c = 0; c < k; ++c) {
    for (int r = 0; r < 3 * n; ++r)
      m.directions(r, c) =
          direction_symbols[static_cast<std::size_t>(c) * 3 * n + r] * kDirectionStep;
  }
  m.variances.resize(k);
  double total = 0.0;
  for (int c = 0; c < k; ++c) total += m.variances[c] = std::max<double>(variances[c], 1e-12);
  m.total_variance = total;
  return m;
}

QuantisedPoseModel quantise(const math::PgaModel& model) {
  QuantisedPoseModel q;
  const int n = model.joint_count();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d v = math::so3_log(model.mean[i]);
    for (int a = 0; a < 3; ++a)
      q.mean_rotvec.push_back(static_cast<float>(std::nearbyint(v[a] / kMeanStep) * kMeanStep));
  }
  for (int c = 0; c < model.component_count(); ++c) {
    for (int r = 0; r < 3 * n; ++r) {
      q.direction_symbols.push_back(
          static_cast<std::int32_t>(std::nearbyint(model.directions(r, c) / kDirectionStep)));
    }
    q.variances.push_back(static_cast<float>(model.variances[c]));
  }
  return q;
}

Bytes write_pose_model(const QuantisedPoseModel& model) {
  ByteWriter w;
  w.varint(model.joint_count());
  w.varint(model.component_count());
  std::vector<std::int32_t> mean_symbols;
  for (float v : model.mean_rotvec)
    mean_symbols.push_back(static_cast<std::int32_t>(std::nearbyint(v / kMeanStep)));
  write_symbols(mean_symbols, 19, w);
  write_symbols(model.direction_symbols, 19, w);
  for (float v : model.variances) w.f32(v);
  return frame_blob(BlobKind::kPoseModel, kPoseModelFormatVersion, w.buffer());
}

Result<QuantisedPoseModel> read_pose_model(ByteView blob, std::string_view what) {
  auto opened = open_blob(blob, BlobKind::kPoseModel, kPoseModelFormatVersion, what);
  if (!opened) return opened.error();
  const std::string where(what);
  auto corrupt = [&](const std::string& message) {
    return make_error(ErrorCode::kCorrupt, where + ": " + message);
  };
  // open_blob takes any version up to the current one.
  if (opened->format_version != kPoseModelFormatVersion)
    return corrupt("written by an unreleased mocarc format " +
                   std::to_string(opened->format_version) + "; re-ingest");
  ByteReader r(opened->payload, where);
  std::uint64_t joints = 0, k = 0;
  if (!r.varint(joints) || !r.varint(k)) return r.error();
  if (joints > kMaxModelJoints) return corrupt(std::to_string(joints) + " joints, too many");
  if (k > kMaxModelComponents || k > 3 * joints)
    return corrupt("impossible component count " + std::to_string(k));
  QuantisedPoseModel q;
  q.mean_rotvec.resize(3 * joints);
  std::vector<std::int32_t> mean_symbols;
  if (Status st = read_symbols(r, 3 * joints, mean_symbols, where + " mean"); !st)
    return st.error();
  for (std::size_t i = 0; i < mean_symbols.size(); ++i) {
    // A rotation vector longer than pi is never written; one far past it is corrupt.
    if (std::abs(static_cast<double>(mean_symbols[i]) * kMeanStep) > 4.0)
      return corrupt("mean rotation out of range");
    q.mean_rotvec[i] = static_cast<float>(mean_symbols[i] * kMeanStep);
  }
  if (Status st = read_symbols(r, 3 * joints * k, q.direction_symbols, where + " directions"); !st)
    return st.error();
  q.variances.resize(k);
  for (float& v : q.variances) {
    if (!r.f32(v)) return r.error();
    if (!(v >= 0.0f) || !std::isfinite(v)) return corrupt("bad variance");
  }
  if (!r.at_end()) return corrupt("trailing bytes");
  return q;
}

std::string topology_hash(const motion::Skeleton& skeleton) {
  ByteWriter w;
  for (const motion::Joint& j : skeleton.joints) {
    w.varint(j.name.size());
    w.bytes(ByteView(reinterpret_cast<const std::uint8_t*>(j.name.data()), j.name.size()));
    w.varint(static_cast<std::uint64_t>(j.parent + 1));
    w.varint(j.channels.size());
    for (motion::ChannelType c : j.channels) w.u8(static_cast<std::uint8_t>(c));
  }
  return content_hash_hex(w.buffer());
}

Result<std::shared_ptr<const SharedPoseModel>> make_shared_pose_model(Bytes blob,
                                                                      std::string topology) {
  auto parsed = read_pose_model(blob, "pose model");
  if (!parsed) return parsed.error();
  auto out = std::make_shared<SharedPoseModel>();
  out->content_hash = content_hash_hex(blob);
  out->topology_hash = std::move(topology);
  out->blob = std::move(blob);
  out->quantised = std::move(*parsed);
  return std::shared_ptr<const SharedPoseModel>(std::move(out));
}

}  // namespace mocarc::codec
