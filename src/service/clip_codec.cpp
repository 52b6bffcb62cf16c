#include "service/clip_codec.h"

#include <charconv>
#include <cstdio>

namespace mocarc::service {

Result<codec::EncodedClip> encode_checked(const codec::Codec& codec,
                                          const motion::Skeleton& skeleton,
                                          const motion::Clip& clip,
                                          const codec::ErrorTarget& target,
                                          const codec::EncodeContext& context,
                                          motion::Clip* decoded_out) {
  // The codec aims 0.1% inside a tolerance: a BVH export rounds angles to 6 decimals of a degree,
  // and that must not carry an extracted file past the bound the archive promises.
  codec::ErrorTarget aim = target;
  if (aim.kind == codec::ErrorTargetKind::kTolerance) aim.value *= 1.0 - 1e-3;
  aim.tolerance_cap *= 1.0 - 1e-3;
  auto encoded = codec.encode(skeleton, clip, aim, context);
  if (!encoded) return encoded.error();
  const auto refs = codec::block_refs(*encoded);
  const auto models = codec::model_refs(*encoded);
  auto decoded =
      codec.decode(skeleton, encoded->header, models, refs, clip.frame_count, 0, clip.frame_count);
  if (!decoded) {
    return make_error(ErrorCode::kToleranceMissed,
                      "the encoder's output does not decode: " + decoded.error().message);
  }
  const motion::ErrorStats stats =
      motion::measure_error(skeleton, clip, *decoded, target.shell_distance);
  char text[200];
  if (const double t = target.frame_tolerance(); t > 0.0 && !(stats.metric_max_err <= t)) {
    if (target.shell_distance > 0.0) {
      std::snprintf(text, sizeof text,
                    "encoder missed the tolerance: shell error %.6g > %.6g at frame %zu (shell "
                    "distance %.6g)",
                    stats.metric_max_err, t, stats.metric_worst_frame, target.shell_distance);
    } else {
      std::snprintf(text, sizeof text,
                    "encoder missed the tolerance: max_err %.6g > %.6g at frame %zu", stats.max_err,
                    t, stats.worst_frame);
    }
    return make_error(ErrorCode::kToleranceMissed, text);
  }
  if (target.kind == codec::ErrorTargetKind::kDistortion && !(stats.d <= target.value)) {
    std::snprintf(text, sizeof text, "encoder missed the target distortion: d %.6g > %.6g", stats.d,
                  target.value);
    return make_error(ErrorCode::kToleranceMissed, text);
  }
  encoded->achieved = stats;
  if (decoded_out) *decoded_out = std::move(*decoded);
  return encoded;
}

Result<motion::Clip> decode_range(const store::ClipPayload& payload, std::int64_t first,
                                  std::int64_t count) {
  return decode_range(payload, payload.blocks, first, count);
}

Result<motion::Clip> decode_range(const store::ClipPayload& payload,
                                  std::span<const store::StoredBlock> blocks, std::int64_t first,
                                  std::int64_t count) {
  const auto codec = codec::make_codec(payload.record.codec);
  if (!codec) {
    return make_error(ErrorCode::kCorrupt, "clip " + std::to_string(payload.record.id) +
                                               " uses codec '" + payload.record.codec +
                                               "', which this build does not know");
  }
  std::vector<codec::BlockRef> refs;
  refs.reserve(blocks.size());
  for (const auto& b : blocks) {
    refs.push_back({b.stream, static_cast<std::uint32_t>(b.first_frame),
                    static_cast<std::uint32_t>(b.frame_count), b.payload});
  }
  std::vector<codec::ModelRef> models;
  models.reserve(payload.models.size());
  for (const auto& m : payload.models) models.push_back({m.content_hash, m.payload});
  auto clip = codec->decode(payload.skeleton, payload.header, models, refs,
                            static_cast<std::size_t>(payload.record.frames), first, count);
  if (!clip) {
    return make_error(clip.error().code, "clip " + std::to_string(payload.record.id) + " (" +
                                             payload.record.name + "): " + clip.error().message);
  }
  return clip;
}

Result<FrameRange> parse_frame_range(std::string_view text, std::int64_t frames) {
  const auto colon = text.find(':');
  auto bad = [&](const std::string& why) {
    return make_error(ErrorCode::kUsage, "--frames '" + std::string(text) + "': " + why);
  };
  if (colon == std::string_view::npos) return bad("expected A:B (either side may be empty)");
  auto side = [&](std::string_view s, std::int64_t fallback, std::int64_t& out) {
    if (s.empty()) {
      out = fallback;
      return true;
    }
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    return ec == std::errc() && end == s.data() + s.size() && out >= 0;
  };
  std::int64_t a = 0, b = 0;
  if (!side(text.substr(0, colon), 0, a) || !side(text.substr(colon + 1), frames, b)) {
    return bad("A and B must be non-negative integers");
  }
  if (a > b) return bad("the range is reversed");
  if (b > frames) {
    return bad("the clip has " + std::to_string(frames) + " frames");
  }
  return FrameRange{a, b - a};
}

}  // namespace mocarc::service
