#include "codec/reference_codec.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "codec/entropy.h"
#include "codec/euler_anchor_section.h"
#include "codec/multiplier_search.h"
#include "codec/quantize.h"
#include "codec/step_allocation.h"
#include "core/blob.h"
#include "motion/kinematics.h"
#include "motion/pose_channels.h"

namespace mocarc::codec {

namespace {

constexpr std::string_view kFramesStream = "frames";
constexpr std::uint32_t kMaxBlockFrames = std::uint32_t{1} << 24;
constexpr std::uint8_t kBodyRaw = 0;
constexpr std::uint8_t kBodyZstd = 1;
constexpr std::uint8_t kChannelVarying = 0;
constexpr std::uint8_t kChannelConstant = 1;
constexpr std::uint8_t kChannelMajorBit = 1;
constexpr std::uint8_t kLinearPredictorBit = 2;
constexpr std::uint8_t kMaxBlockCoding = kChannelMajorBit | kLinearPredictorBit;
constexpr std::size_t kMaxVarintBytes = 10;
constexpr int kRankingZstdLevel = 3;
// Rate search (codec/multiplier_search.h): multipliers 2^-12 to 2^24 of the bound's steps, then 5
// bisections; a multiplier found by halving is kept as found.
constexpr int kMaxHalvings = 12;
constexpr MultiplierSchedule kRateSearch{24, kMaxHalvings, 5, false};

Error corrupt(const std::string& what, const std::string& message) {
  return make_error(ErrorCode::kCorrupt, what + ": " + message);
}

std::string frame_span(std::size_t first, std::size_t count) {
  return "frames " + std::to_string(first) + ".." + std::to_string(first + count);
}

// "Hips.Zrotation" for channel `c` of a source row.
std::string channel_label(const motion::Skeleton& skeleton, std::size_t c) {
  for (const motion::Joint& j : skeleton.joints) {
    if (c < j.channels.size()) return j.name + "." + motion::channel_name(j.channels[c]);
    c -= j.channels.size();
  }
  return "#" + std::to_string(c);
}

struct Header {
  std::uint32_t block_frames = kReferenceBlockFrames;
  std::uint64_t frame_count = 0;
  double frame_time_s = 0.0;
  std::vector<double> step;  // per channel, an f32 value
  std::vector<bool> constant;
  std::vector<std::int64_t> constant_value;  // quantized; 0 for varying channels
  std::vector<int> varying;                  // indices of the varying channels, ascending
  std::vector<motion::EulerAnchor> euler_anchors;
};

Bytes serialize_header(const Header& h, const motion::Skeleton& skeleton, int zstd_level) {
  ByteWriter body;
  body.varint(h.block_frames);
  body.varint(h.frame_count);
  body.f64(h.frame_time_s);
  body.varint(h.step.size());
  for (std::size_t c = 0; c < h.step.size(); ++c) {
    body.f32(static_cast<float>(h.step[c]));
    body.u8(h.constant[c] ? kChannelConstant : kChannelVarying);
    if (h.constant[c]) body.svarint(h.constant_value[c]);
  }
  const Bytes compressed = zstd_compress(ByteView(body.buffer()), zstd_level);
  ByteWriter payload;
  write_euler_anchors(payload, skeleton, h.euler_anchors);
  if (compressed.size() < body.size()) {
    payload.u8(kBodyZstd);
    payload.bytes(ByteView(compressed));
  } else {
    payload.u8(kBodyRaw);
    payload.bytes(ByteView(body.buffer()));
  }
  return frame_blob(BlobKind::kReferenceHeader, kReferenceHeaderVersion,
                    ByteView(payload.buffer()));
}

Result<Header> parse_header(ByteView blob, const motion::Skeleton& skeleton, int expected_channels,
                            std::size_t total_frames) {
  const std::string what = "reference header";
  Result<OpenedBlob> opened =
      open_blob(blob, BlobKind::kReferenceHeader, kReferenceHeaderVersion, what);
  if (!opened) return opened.error();
  if (opened->format_version != kReferenceHeaderVersion) {
    return make_error(ErrorCode::kCorrupt, what + ": written by an unreleased mocarc format " +
                                               std::to_string(opened->format_version) +
                                               "; re-ingest");
  }
  ByteReader anchor_reader(opened->payload, what);
  auto anchors = read_euler_anchors(anchor_reader, skeleton, total_frames, what);
  if (!anchors) return anchors.error();
  const ByteView payload = opened->payload.subspan(anchor_reader.position());
  if (payload.empty()) return corrupt(what, "empty payload");
  Bytes decompressed;
  ByteView body = payload.subspan(1);
  if (payload[0] == kBodyZstd) {
    // The largest body a skeleton of this many channels can have.
    const std::size_t cap =
        64 + static_cast<std::size_t>(expected_channels) * (4 + 1 + kMaxVarintBytes);
    Result<Bytes> inflated = zstd_decompress(body, cap, what + " body");
    if (!inflated) return inflated.error();
    decompressed = std::move(inflated.value());
    body = ByteView(decompressed);
  } else if (payload[0] != kBodyRaw) {
    return corrupt(what, "at byte 0: unknown body coding " + std::to_string(payload[0]));
  }

  ByteReader r(body, what + " body");
  Header h;
  h.euler_anchors = std::move(*anchors);
  std::uint64_t block_frames = 0, channels = 0;
  if (!r.varint(block_frames) || !r.varint(h.frame_count) || !r.f64(h.frame_time_s) ||
      !r.varint(channels)) {
    return r.error();
  }
  if (block_frames == 0 || block_frames > kMaxBlockFrames) {
    return corrupt(what, "block size " + std::to_string(block_frames) + " frames is outside 1.." +
                             std::to_string(kMaxBlockFrames));
  }
  h.block_frames = static_cast<std::uint32_t>(block_frames);
  if (!std::isfinite(h.frame_time_s) || h.frame_time_s < 0.0) {
    return corrupt(what, "frame time is not a finite number >= 0");
  }
  if (channels != static_cast<std::uint64_t>(expected_channels)) {
    return corrupt(what, "holds " + std::to_string(channels) + " channels, the skeleton has " +
                             std::to_string(expected_channels));
  }
  h.step.resize(channels);
  h.constant.resize(channels);
  h.constant_value.assign(channels, 0);
  for (std::size_t c = 0; c < channels; ++c) {
    float step = 0.0f;
    std::uint8_t kind = 0;
    if (!r.f32(step) || !r.u8(kind)) return r.error();
    if (!std::isfinite(step) || !(step > 0.0f)) {
      return corrupt(what, "channel " + std::to_string(c) + " has step " + std::to_string(step) +
                               ", not a finite number > 0");
    }
    h.step[c] = step;
    if (kind == kChannelConstant) {
      std::int64_t q = 0;
      if (!r.svarint(q)) return r.error();
      if (q > kMaxQuantized || q < -kMaxQuantized) {
        return corrupt(what, "channel " + std::to_string(c) + " constant is out of range");
      }
      h.constant[c] = true;
      h.constant_value[c] = q;
    } else if (kind == kChannelVarying) {
      h.varying.push_back(static_cast<int>(c));
    } else {
      return corrupt(what, "at byte " + std::to_string(r.position() - 1) + ": channel " +
                               std::to_string(c) + " has unknown kind " + std::to_string(kind));
    }
  }
  if (!r.at_end()) {
    return corrupt(what, std::to_string(r.remaining()) + " bytes follow the last channel");
  }
  return h;
}

// Varints of the residuals of one block of the varying channels (`q`: frames x varying,
// row-major) in the given coding.
Bytes block_residual_varints(const std::vector<std::int64_t>& q, std::size_t frames,
                             std::size_t varying, std::uint8_t coding) {
  const Predictor predictor =
      (coding & kLinearPredictorBit) ? Predictor::kLinear : Predictor::kPrevious;
  std::vector<std::int64_t> residual(q.size());
  std::vector<std::int64_t> column(frames);
  for (std::size_t v = 0; v < varying; ++v) {
    predict_residuals(predictor, q.data() + v, frames, varying, column.data());
    for (std::size_t t = 0; t < frames; ++t) residual[t * varying + v] = column[t];
  }
  ByteWriter w;
  if (coding & kChannelMajorBit) {
    for (std::size_t v = 0; v < varying; ++v) {
      for (std::size_t t = 0; t < frames; ++t) w.svarint(residual[t * varying + v]);
    }
  } else {
    for (std::int64_t r : residual) w.svarint(r);
  }
  return w.take();
}

Bytes encode_block(const Header& h, const std::vector<std::int64_t>& all_q, std::size_t channels,
                   std::size_t first, std::size_t frames, const ReferenceOptions& options) {
  const std::size_t varying = h.varying.size();
  std::vector<std::int64_t> q(frames * varying);
  for (std::size_t t = 0; t < frames; ++t) {
    for (std::size_t v = 0; v < varying; ++v) {
      q[t * varying + v] = all_q[(first + t) * channels + h.varying[v]];
    }
  }
  // The codings are ranked at a fast zstd level (the ranking rarely changes with the level, and
  // the high levels cost most of the encoding time); the winner is compressed at the real level.
  std::uint8_t best_coding = options.forced_block_coding.value_or(0);
  Bytes best_varints;
  if (varying > 0) {
    const int ranking_level = std::min(options.zstd_level, kRankingZstdLevel);
    std::size_t best_size = 0;
    for (std::uint8_t coding = 0; coding <= kMaxBlockCoding; ++coding) {
      if (options.forced_block_coding && *options.forced_block_coding != coding) continue;
      Bytes varints = block_residual_varints(q, frames, varying, coding);
      const std::size_t size = zstd_compress(ByteView(varints), ranking_level).size();
      if (best_varints.empty() || size < best_size) {
        best_size = size;
        best_coding = coding;
        best_varints = std::move(varints);
      }
    }
  }
  ByteWriter payload;
  payload.varint(first);
  payload.varint(frames);
  payload.u8(best_coding);
  if (varying > 0)
    payload.bytes(ByteView(zstd_compress(ByteView(best_varints), options.zstd_level)));
  return frame_blob(BlobKind::kReferenceBlock, kReferenceFormatVersion, ByteView(payload.buffer()));
}

// Quantized varying channels of one block (frames x varying, row-major).
Status decode_block(const Header& h, ByteView blob, std::size_t first, std::size_t frames,
                    std::vector<std::int64_t>& q) {
  const std::string what = "reference block at " + frame_span(first, frames);
  Result<OpenedBlob> opened =
      open_blob(blob, BlobKind::kReferenceBlock, kReferenceFormatVersion, what);
  if (!opened) return opened.error();
  ByteReader r(opened->payload, what);
  std::uint64_t stored_first = 0, stored_frames = 0;
  std::uint8_t coding = 0;
  if (!r.varint(stored_first) || !r.varint(stored_frames) || !r.u8(coding)) return r.error();
  if (stored_first != first || stored_frames != frames) {
    return corrupt(what, "holds " + frame_span(stored_first, stored_frames));
  }
  if (coding > kMaxBlockCoding) {
    return corrupt(what, "at byte " + std::to_string(r.position() - 1) + ": unknown coding " +
                             std::to_string(coding));
  }
  const std::size_t varying = h.varying.size();
  q.assign(frames * varying, 0);
  if (varying == 0) {
    if (!r.at_end()) return corrupt(what, "holds residuals but no channel varies");
    return Status::success();
  }
  ByteView compressed;
  (void)r.bytes(r.remaining(), compressed);
  Result<Bytes> varints =
      zstd_decompress(compressed, frames * varying * kMaxVarintBytes, what + " residuals");
  if (!varints) return varints.error();
  ByteReader vr(ByteView(*varints), what + " residuals");
  const Predictor predictor =
      (coding & kLinearPredictorBit) ? Predictor::kLinear : Predictor::kPrevious;
  auto read_sample = [&](std::size_t t, std::size_t v) {
    std::int64_t residual = 0;
    if (!vr.svarint(residual)) return false;
    if (!reconstruct_sample(predictor, t, varying, residual, q.data() + t * varying + v)) {
      return vr.fail("residual of channel " + std::to_string(h.varying[v]) + " at frame " +
                     std::to_string(first + t) + " leaves the quantizer's range");
    }
    return true;
  };
  if (coding & kChannelMajorBit) {
    for (std::size_t v = 0; v < varying; ++v) {
      for (std::size_t t = 0; t < frames; ++t) {
        if (!read_sample(t, v)) return vr.error();
      }
    }
  } else {
    for (std::size_t t = 0; t < frames; ++t) {
      for (std::size_t v = 0; v < varying; ++v) {
        if (!read_sample(t, v)) return vr.error();
      }
    }
  }
  if (!vr.at_end()) {
    return corrupt(what + " residuals",
                   std::to_string(vr.remaining()) + " bytes follow the last residual");
  }
  return Status::success();
}

// ---- Encoder ------------------------------------------------------------------------------

Status check_clip(const motion::Skeleton& skeleton, const motion::Clip& clip) {
  auto invalid = [](const std::string& m) {
    return make_error(ErrorCode::kInvalidInput, "reference encoder: " + m);
  };
  const std::size_t translated = skeleton.translated_joints().size();
  if (clip.joint_count != skeleton.joint_count() ||
      clip.translated_joints != skeleton.translated_joints() ||
      clip.rotations.size() != clip.frame_count * static_cast<std::size_t>(clip.joint_count) ||
      clip.translations.size() != clip.frame_count * translated) {
    return invalid("the clip's arrays do not match the skeleton (" +
                   std::to_string(clip.joint_count) + " joints in the clip, " +
                   std::to_string(skeleton.joint_count()) + " in the skeleton)");
  }
  if (clip.frame_count > std::numeric_limits<std::uint32_t>::max()) {
    return invalid(std::to_string(clip.frame_count) + " frames is over the cap of 2^32 - 1");
  }
  if (!std::isfinite(clip.frame_time_s) || clip.frame_time_s < 0.0) {
    return invalid("frame time is not a finite number >= 0");
  }
  return Status::success();
}

// What a trial's measured stats must meet: the metric's max error <= limit, or d <= limit, and
// then the metric's max error <= cap when a cap is set.
struct Goal {
  bool on_max_err = true;
  double limit = 0.0;
  double cap = 0.0;
  bool met(const motion::ErrorStats& s) const {
    if (on_max_err) return s.metric_max_err <= limit;
    return s.d <= limit && (cap <= 0.0 || s.metric_max_err <= cap);
  }
};

// ||A - E(A)||_F (the denominator of d) and the RMS distance of the points from their centroid.
struct Spread {
  double frobenius = 0.0;
  double pose_rms = 0.0;
};

Spread measure_spread(const motion::Skeleton& skeleton, const motion::Clip& clip) {
  Spread s;
  if (clip.frame_count == 0) return s;
  const motion::ForwardKinematics fk(skeleton);
  const std::size_t points = fk.point_count();
  const std::vector<Eigen::Vector3d> a = fk.all_positions(clip);
  std::vector<Eigen::Vector3d> mean(points, Eigen::Vector3d::Zero());
  for (std::size_t f = 0; f < clip.frame_count; ++f) {
    for (std::size_t p = 0; p < points; ++p) mean[p] += a[f * points + p];
  }
  for (Eigen::Vector3d& m : mean) m /= static_cast<double>(clip.frame_count);
  double sum = 0.0;
  for (std::size_t f = 0; f < clip.frame_count; ++f) {
    for (std::size_t p = 0; p < points; ++p) sum += (a[f * points + p] - mean[p]).squaredNorm();
  }
  s.frobenius = std::sqrt(sum);
  if (points > 0) {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (std::size_t p = 0; p < points; ++p) centroid += a[p];
    centroid /= static_cast<double>(points);
    double rms = 0.0;
    for (std::size_t p = 0; p < points; ++p) rms += (a[p] - centroid).squaredNorm();
    s.pose_rms = std::sqrt(rms / static_cast<double>(points));
  }
  return s;
}

// The tolerance that the bound-derived steps start from, and the goal the rate search meets.
struct Plan {
  double tolerance = 0.0;
  Goal goal;
};

Plan plan_for_distortion(const motion::Skeleton& skeleton, const motion::Clip& clip,
                         const ErrorTarget& target) {
  const Spread spread = measure_spread(skeleton, clip);
  const double samples = static_cast<double>(clip.frame_count) * skeleton.point_count();
  // Below this RMS spread (relative to the pose's size) the motion is rounding noise: a clip
  // whose identical frames differ in the last bits must not ask for steps of 1e-15.
  const double still_rms = 1e-9 * std::max(spread.pose_rms, 1.0);
  if (samples > 0.0 && spread.frobenius > still_rms * std::sqrt(samples)) {
    // max_err <= T gives ||A - A'||_F <= T sqrt(frames * points), hence d <= D for this T.
    return {target.value * spread.frobenius / (100.0 * std::sqrt(samples)), {false, target.value}};
  }
  // A clip without motion (0 or 1 frame, or a still pose) has no spread and d is undefined
  // (any error makes it infinite): meet D percent of the pose's size as a tolerance instead,
  // or of one source unit when every point coincides.
  const double scale = spread.pose_rms > 0.0 ? spread.pose_rms : 1.0;
  const double tolerance = target.value / 100.0 * scale;
  return {tolerance, {true, tolerance}};
}

Plan plan_for(const motion::Skeleton& skeleton, const motion::Clip& clip,
              const ErrorTarget& target) {
  if (target.kind == ErrorTargetKind::kTolerance) return {target.value, {true, target.value}};
  Plan plan = plan_for_distortion(skeleton, clip, target);
  if (target.tolerance_cap > 0.0) {
    // Both: the bound's steps start from the smaller tolerance; the search meets both.
    plan.tolerance = std::min(plan.tolerance, target.tolerance_cap);
    if (plan.goal.on_max_err) {
      plan.goal.limit = std::min(plan.goal.limit, target.tolerance_cap);
    } else {
      plan.goal.cap = target.tolerance_cap;
    }
  }
  return plan;
}

struct Trial {
  bool quantized = false;       // false: some value is beyond the quantizer's range at these steps
  std::size_t bad_channel = 0;  // the channel that was, when !quantized
  std::vector<double> step;
  std::vector<std::int64_t> q;  // frames x channels
  motion::ErrorStats stats;
};

class RateSearch {
 public:
  RateSearch(const motion::Skeleton& skeleton, const motion::Clip& clip,
             const std::vector<double>& rows, const ChannelSteps& base, const Goal& goal,
             double shell_distance)
      : skeleton_(skeleton),
        clip_(clip),
        rows_(rows),
        base_(base),
        goal_(goal),
        shell_distance_(shell_distance) {}

  Trial run(double multiplier) const {
    Trial trial;
    const std::size_t channels = base_.step.size();
    trial.step.resize(channels);
    for (std::size_t c = 0; c < channels; ++c) {
      const double scaled = base_.scalable[c] ? base_.step[c] * multiplier : base_.step[c];
      // Steps are stored as f32: use exactly the stored value.
      const float stored = static_cast<float>(std::min(scaled, 1e38));
      if (!std::isnormal(stored)) {
        trial.bad_channel = c;
        return trial;
      }
      trial.step[c] = stored;
    }
    trial.q.resize(rows_.size());
    std::vector<double> decoded(rows_.size());
    for (std::size_t i = 0; i < rows_.size(); ++i) {
      const double step = trial.step[i % channels];
      if (!quantize(rows_[i], step, trial.q[i])) {
        trial.bad_channel = i % channels;
        return trial;
      }
      decoded[i] = dequantize(trial.q[i], step);
    }
    trial.quantized = true;
    // Positions alone are measured: no anchors needed.
    const motion::Clip clip =
        motion::frames_from_rows(skeleton_, clip_.frame_time_s, decoded, clip_.frame_count);
    trial.stats = motion::measure_error(skeleton_, clip_, clip, shell_distance_);
    return trial;
  }

  bool passes(const Trial& t) const { return t.quantized && goal_.met(t.stats); }

  // The trial with the largest multiplier found that meets the goal; nothing when even the
  // bound-derived steps halved kMaxHalvings times miss it.
  std::optional<std::pair<double, Trial>> best() const {
    std::optional<Trial> pass;
    const std::optional<double> found = search_multiplier(kRateSearch, [&](double m) {
      Trial t = run(m);
      if (!passes(t)) return false;
      pass = std::move(t);
      return true;
    });
    if (!found) return std::nullopt;
    return std::make_pair(*found, std::move(*pass));
  }

 private:
  const motion::Skeleton& skeleton_;
  const motion::Clip& clip_;
  const std::vector<double>& rows_;
  const ChannelSteps& base_;
  Goal goal_;
  double shell_distance_ = 0.0;
};

Header make_header(const Trial& trial, const motion::Clip& clip, std::size_t channels,
                   std::uint32_t block_frames) {
  Header h;
  h.block_frames = block_frames;
  h.frame_count = clip.frame_count;
  h.frame_time_s = clip.frame_time_s;
  h.euler_anchors = clip.euler_anchors;
  h.step = trial.step;
  h.constant.assign(channels, true);
  h.constant_value.assign(channels, 0);
  for (std::size_t c = 0; c < channels; ++c) {
    if (clip.frame_count == 0) continue;
    const std::int64_t first = trial.q[c];
    bool constant = true;
    for (std::size_t f = 1; f < clip.frame_count && constant; ++f) {
      constant = trial.q[f * channels + c] == first;
    }
    h.constant[c] = constant;
    if (constant) {
      h.constant_value[c] = first;
    } else {
      h.varying.push_back(static_cast<int>(c));
    }
  }
  return h;
}

}  // namespace

Status ReferenceOptions::validate() const {
  if (block_frames == 0 || block_frames > kMaxBlockFrames) {
    return make_error(ErrorCode::kUsage,
                      "reference encoder: block size " + std::to_string(block_frames) +
                          " frames is outside 1.." + std::to_string(kMaxBlockFrames));
  }
  if (zstd_level < 1 || zstd_level > 22) {
    return make_error(ErrorCode::kUsage, "reference encoder: zstd level " +
                                             std::to_string(zstd_level) + " is outside 1..22");
  }
  if (forced_block_coding && *forced_block_coding > 3) {
    return make_error(ErrorCode::kUsage, "reference encoder: block coding " +
                                             std::to_string(*forced_block_coding) +
                                             " is outside 0..3");
  }
  return Status::success();
}

Result<EncodedClip> ReferenceCodec::encode(const motion::Skeleton& skeleton,
                                           const motion::Clip& clip, const ErrorTarget& target,
                                           const EncodeContext& /*context*/) const {
  MOCARC_RETURN_IF_ERROR(options_.validate());
  MOCARC_RETURN_IF_ERROR(target.validate());
  MOCARC_RETURN_IF_ERROR(check_clip(skeleton, clip));
  MOCARC_RETURN_IF_ERROR(
      check_euler_anchors(skeleton, clip.frame_count, clip.euler_anchors, "reference encoder"));
  const motion::PoseChannels pose(skeleton);
  const std::size_t channels = pose.channel_count();
  const std::vector<double> rows = pose.all_rows(clip);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (!std::isfinite(rows[i])) {
      return make_error(ErrorCode::kInvalidInput,
                        "reference encoder: frame " + std::to_string(i / channels) + ", channel " +
                            channel_label(skeleton, i % channels) + " is not finite");
    }
  }

  const Plan plan = plan_for(skeleton, clip, target);
  const ChannelSteps base = tolerance_steps(skeleton, clip, plan.tolerance, target.shell_distance);
  const RateSearch search(skeleton, clip, rows, base, plan.goal, target.shell_distance);
  std::optional<std::pair<double, Trial>> found = search.best();
  if (!found) {
    const Trial bound = search.run(1.0);
    const std::string why =
        bound.quantized
            ? "steps 2^-" + std::to_string(kMaxHalvings) + " of the bound still give max_err " +
                  std::to_string(search.run(std::ldexp(1.0, -kMaxHalvings)).stats.metric_max_err)
            : "channel " + channel_label(skeleton, bound.bad_channel) +
                  " would need a step too fine for its values";
    return make_error(ErrorCode::kToleranceMissed,
                      "reference encoder: cannot meet " + target.describe() + ": " + why);
  }

  // The search measured the decoded values; measure the decoded bytes too, and step down in the
  // (unexpected) case they differ.
  for (int attempt = 0; found && attempt < kMaxHalvings; ++attempt) {
    const Trial& trial = found->second;
    const Header header = make_header(trial, clip, channels, options_.block_frames);
    EncodedClip out;
    out.codec = std::string(name());
    out.header = serialize_header(header, skeleton, options_.zstd_level);
    out.euler_anchor_bytes = euler_anchors_bytes(skeleton, header.euler_anchors);
    out.segments.push_back({0, static_cast<std::uint32_t>(clip.frame_count), -1, ""});
    for (std::size_t first = 0; first < clip.frame_count; first += header.block_frames) {
      const std::size_t frames =
          std::min<std::size_t>(header.block_frames, clip.frame_count - first);
      EncodedBlock block;
      block.stream = std::string(kFramesStream);
      block.first_frame = static_cast<std::uint32_t>(first);
      block.frame_count = static_cast<std::uint32_t>(frames);
      block.payload = encode_block(header, trial.q, channels, first, frames, options_);
      out.blocks.push_back(std::move(block));
    }
    std::vector<BlockRef> refs;
    for (const EncodedBlock& b : out.blocks) {
      refs.push_back({b.stream, b.first_frame, b.frame_count, ByteView(b.payload)});
    }
    Result<motion::Clip> decoded =
        decode(skeleton, ByteView(out.header), refs, clip.frame_count, 0, clip.frame_count);
    if (!decoded) return decoded.error();
    out.achieved = motion::measure_error(skeleton, clip, *decoded, target.shell_distance);
    if (plan.goal.met(out.achieved)) return out;
    const double multiplier = found->first / 2.0;
    Trial smaller = search.run(multiplier);
    if (!search.passes(smaller)) break;
    found = std::make_pair(multiplier, std::move(smaller));
  }
  return make_error(ErrorCode::kToleranceMissed,
                    "reference encoder: cannot meet " + target.describe() +
                        ": the decoded bytes miss it at every step tried");
}

Result<motion::Clip> ReferenceCodec::decode(const motion::Skeleton& skeleton, ByteView header,
                                            std::span<const ModelRef> /*models*/,
                                            std::span<const BlockRef> blocks,
                                            std::size_t total_frames, std::size_t first,
                                            std::size_t count) const {
  if (first > total_frames || count > total_frames - first) {
    return make_error(ErrorCode::kUsage, "reference decoder: " + std::to_string(count) +
                                             " frames from frame " + std::to_string(first) +
                                             " are outside the clip's " +
                                             std::to_string(total_frames) + " frames");
  }
  const motion::PoseChannels pose(skeleton);
  const std::size_t channels = pose.channel_count();
  Result<Header> parsed = parse_header(header, skeleton, static_cast<int>(channels), total_frames);
  if (!parsed) return parsed.error();
  const Header& h = *parsed;
  if (h.frame_count != total_frames) {
    return corrupt("reference header", "holds " + std::to_string(h.frame_count) +
                                           " frames, the clip has " + std::to_string(total_frames));
  }

  std::vector<double> rows(count * channels);
  for (std::size_t t = 0; t < count; ++t) {
    for (std::size_t c = 0; c < channels; ++c) {
      if (h.constant[c]) rows[t * channels + c] = dequantize(h.constant_value[c], h.step[c]);
    }
  }
  if (count > 0) {
    const std::size_t block_frames = h.block_frames;
    const std::size_t first_block = first / block_frames;
    const std::size_t last_block = (first + count - 1) / block_frames;
    std::vector<const BlockRef*> needed(last_block - first_block + 1, nullptr);
    for (const BlockRef& b : blocks) {
      if (b.stream != kFramesStream) continue;
      const std::size_t b_first = b.first_frame, b_end = b_first + b.frame_count;
      if (b.frame_count == 0 || b_end <= first || b_first >= first + count) continue;
      const std::size_t expected =
          std::min(block_frames, total_frames - std::min(b_first, total_frames));
      if (b_first % block_frames != 0 || b_first >= total_frames || b.frame_count != expected) {
        return corrupt("reference decoder", "block at " + frame_span(b_first, b.frame_count) +
                                                " does not match the block size of " +
                                                std::to_string(block_frames) + " frames");
      }
      const BlockRef*& slot = needed[b_first / block_frames - first_block];
      if (slot != nullptr) {
        return corrupt("reference decoder", "two blocks for " + frame_span(b_first, b.frame_count));
      }
      slot = &b;
    }
    std::vector<std::int64_t> q;
    const std::size_t varying = h.varying.size();
    for (std::size_t i = 0; i < needed.size(); ++i) {
      const std::size_t b_first = (first_block + i) * block_frames;
      const std::size_t b_frames = std::min(block_frames, total_frames - b_first);
      if (needed[i] == nullptr) {
        return corrupt("reference decoder",
                       "the block for " + frame_span(b_first, b_frames) + " is missing");
      }
      MOCARC_RETURN_IF_ERROR(decode_block(h, needed[i]->payload, b_first, b_frames, q));
      const std::size_t from = std::max(first, b_first);
      const std::size_t to = std::min(first + count, b_first + b_frames);
      for (std::size_t f = from; f < to; ++f) {
        double* row = rows.data() + (f - first) * channels;
        const std::int64_t* block_row = q.data() + (f - b_first) * varying;
        for (std::size_t v = 0; v < varying; ++v) {
          row[h.varying[v]] = dequantize(block_row[v], h.step[h.varying[v]]);
        }
      }
    }
  }
  // The anchors are the header's, cut to the range.
  motion::Clip out = motion::frames_from_rows(skeleton, h.frame_time_s, rows, count);
  out.euler_anchors =
      motion::anchors_of_range(h.euler_anchors, skeleton.joint_count(), first, count);
  return out;
}

}  // namespace mocarc::codec
