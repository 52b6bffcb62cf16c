// Round trip: bytes become a clip (channel values of a small skeleton, as random walks), which a
// codec encodes under an error target and decodes. What decodes must meet the target the encoder
// accepted (every frame within a tolerance, or d at most the distortion asked where the clip
// moves), and any frame range must decode to the same frames as the whole clip.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include "codec/codec.h"
#include "codec/pga_codec.h"
#include "codec/reference_codec.h"
#include "fuzz_support.h"
#include "motion/metrics.h"
#include "motion/pose_channels.h"
#include "motion/test_skeletons.h"

using namespace mocarc;

namespace {

constexpr std::size_t kMaxFrames = 48;
constexpr double kTolerances[] = {0.01, 0.1, 1.0};
constexpr double kDistortions[] = {1.0, 5.0, 20.0};

bool same_frames(const motion::Clip& a, const motion::Clip& b) {
  if (a.frame_count != b.frame_count || a.rotations.size() != b.rotations.size() ||
      a.translations.size() != b.translations.size())
    return false;
  for (std::size_t i = 0; i < a.rotations.size(); ++i) {
    if (std::memcmp(a.rotations[i].coeffs().data(), b.rotations[i].coeffs().data(),
                    4 * sizeof(double)) != 0)
      return false;
  }
  for (std::size_t i = 0; i < a.translations.size(); ++i) {
    if (std::memcmp(a.translations[i].data(), b.translations[i].data(), 3 * sizeof(double)) != 0)
      return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const bool use_pga = in.ConsumeBool();
  const bool tolerance = in.ConsumeBool();
  const std::size_t target_index = in.ConsumeIntegralInRange<std::size_t>(0, 2);
  motion::Skeleton skeleton = motion::testing::small_skeleton();
  skeleton.joints.resize(in.ConsumeIntegralInRange<std::size_t>(1, skeleton.joints.size()));
  const std::size_t frames = in.ConsumeIntegralInRange<std::size_t>(1, kMaxFrames);

  // Each channel starts anywhere in +-180 (degrees, or units for positions) and walks by steps
  // of at most 4.
  const motion::PoseChannels channels(skeleton);
  const auto n = static_cast<std::size_t>(channels.channel_count());
  std::vector<double> rows(frames * n);
  for (std::size_t c = 0; c < n; ++c) rows[c] = in.ConsumeIntegral<std::int8_t>() * (180.0 / 128);
  for (std::size_t f = 1; f < frames; ++f) {
    for (std::size_t c = 0; c < n; ++c)
      rows[f * n + c] = rows[(f - 1) * n + c] + in.ConsumeIntegral<std::int8_t>() / 32.0;
  }
  const motion::Clip clip = motion::clip_from_rows(skeleton, 1.0 / 30, rows, frames);

  const codec::ErrorTarget target{
      tolerance ? codec::ErrorTargetKind::kTolerance : codec::ErrorTargetKind::kDistortion,
      tolerance ? kTolerances[target_index] : kDistortions[target_index]};
  std::unique_ptr<codec::Codec> codec;
  if (use_pga) {
    codec = std::make_unique<codec::PgaCodec>();
  } else {
    codec = std::make_unique<codec::ReferenceCodec>();
  }
  auto encoded = codec->encode(skeleton, clip, target);
  if (!encoded) return 0;  // a target the encoder cannot meet is refused, not a finding
  const auto blocks = codec::block_refs(*encoded);
  const auto models = codec::model_refs(*encoded);
  auto decoded = codec->decode(skeleton, encoded->header, models, blocks, frames, 0, frames);
  fuzz::require(decoded.ok(), "what the encoder wrote decodes");
  fuzz::require(decoded->frame_count == frames, "every frame decodes");
  const motion::ErrorStats error = motion::measure_error(skeleton, clip, *decoded);
  const double slack = 1.0 + 1e-9;
  if (tolerance) {
    fuzz::require(error.max_err <= target.value * slack, "every frame is within the tolerance");
  } else if (!std::isinf(error.d)) {
    // A still clip has no spread and no d (any error makes it infinite): the codecs meet D
    // percent of the pose's size there instead, and the service refuses what misses d.
    fuzz::require(error.d <= target.value * slack, "d is at most the distortion asked");
  }

  const std::size_t first = in.ConsumeIntegralInRange<std::size_t>(0, frames - 1);
  const std::size_t count = in.ConsumeIntegralInRange<std::size_t>(1, frames - first);
  auto range = codec->decode(skeleton, encoded->header, models, blocks, frames, first, count);
  fuzz::require(range.ok(), "a range decodes");
  fuzz::require(same_frames(*range, decoded->slice(first, count)),
                "a range decodes to the frames of the whole clip");
  return 0;
}
