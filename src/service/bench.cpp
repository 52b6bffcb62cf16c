#include "service/bench.h"

#include <algorithm>
#include <chrono>

#include "codec/codec.h"
#include "codec/pga_codec.h"
#include "io/asf_amc_reader.h"
#include "io/bvh_reader.h"
#include "service/clip_codec.h"
#include "service/source_scan.h"

namespace mocarc::service {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

constexpr int kDecodeRuns = 5;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Decodes the whole clip kDecodeRuns times, recording each run's seconds; returns the last result
// (or the first error).
Result<motion::Clip> decode_timed(const codec::Codec& codec, const motion::Skeleton& skeleton,
                                  const codec::EncodedClip& encoded,
                                  const std::vector<codec::ModelRef>& models,
                                  const std::vector<codec::BlockRef>& refs, std::size_t frames,
                                  std::vector<double>& seconds) {
  for (int run = 1;; ++run) {
    const auto start = Clock::now();
    auto decoded = codec.decode(skeleton, encoded.header, models, refs, frames, 0, frames);
    seconds.push_back(seconds_since(start));
    if (!decoded || run == kDecodeRuns) return decoded;
  }
}

}  // namespace

BenchSummary run_bench(const std::vector<std::string>& paths, const BenchOptions& options) {
  BenchSummary summary;
  summary.total.name = "total";
  std::unique_ptr<codec::Codec> codec = codec::make_codec(options.codec);
  if (options.codec == "pga" && options.pga_variant != "auto") {
    codec::PgaOptions pga;
    pga.forced_variant =
        options.pga_variant == "ik" ? codec::PgaVariant::kIk : codec::PgaVariant::kCoefficients;
    codec = std::make_unique<codec::PgaCodec>(pga);
  }
  double encode_s = 0.0, decode_s = 0.0;
  for (const SourceItem& item : scan_sources(paths, std::nullopt)) {
    BenchClip c;
    c.name = item.name;
    auto motion = item.asf_path.empty() ? io::read_bvh_file(item.path)
                                        : io::read_asf_amc_files(item.asf_path, item.path);
    auto target = options.target.resolve(options.units);
    if (!item.problem.empty() || !motion || !target || !codec) {
      c.error = !item.problem.empty() ? item.problem
                : !motion             ? motion.error().message
                : !target             ? target.error().message
                                      : "unknown codec";
      summary.clips.push_back(std::move(c));
      continue;
    }
    const motion::Clip& clip = motion->clip;
    const auto start = Clock::now();
    auto encoded = codec->encode(motion->skeleton, clip, *target);
    const double e_s = seconds_since(start);
    if (!encoded) {
      c.error = encoded.error().message;
      summary.clips.push_back(std::move(c));
      continue;
    }
    const std::vector<codec::BlockRef> refs = codec::block_refs(*encoded);
    const std::vector<codec::ModelRef> models = codec::model_refs(*encoded);
    c.stored_bytes = static_cast<std::int64_t>(encoded->header.size());
    for (const auto& b : encoded->blocks)
      c.stored_bytes += static_cast<std::int64_t>(b.payload.size());
    for (const auto& m : encoded->models)
      c.stored_bytes += static_cast<std::int64_t>(m.payload.size());
    // The median of several decodes: one run is at the mercy of a page fault or a preemption.
    std::vector<double> decode_runs;
    auto decoded = decode_timed(*codec, motion->skeleton, *encoded, models, refs, clip.frame_count,
                                decode_runs);
    const double d_s = decode_runs.empty() ? 0.0 : median(decode_runs);
    if (!decoded) {
      c.error = decoded.error().message;
      summary.clips.push_back(std::move(c));
      continue;
    }
    const motion::ErrorStats stats =
        motion::measure_error(motion->skeleton, clip, *decoded, target->shell_distance);
    c.variant = encoded->variant;
    c.frames = static_cast<std::int64_t>(clip.frame_count);
    c.fps = clip.frame_time_s > 0 ? 1.0 / clip.frame_time_s : 0.0;
    c.raw_f32_bytes = 4 * static_cast<std::int64_t>(motion->source_channel_count) * c.frames;
    c.ratio = c.stored_bytes > 0 ? static_cast<double>(c.raw_f32_bytes) / c.stored_bytes : 0.0;
    c.d = stats.d;
    c.max_err = stats.max_err;
    c.mean_err = stats.mean_err;
    c.shell_distance = target->shell_distance;
    c.metric_max_err = stats.metric_max_err;
    if (const auto cm = centimetres_per_unit(options.units)) {
      c.shell_distance_cm = c.shell_distance * *cm;
      c.metric_max_err_cm = c.metric_max_err * *cm;
    }
    const double frames = std::max<double>(1.0, static_cast<double>(c.frames));
    c.encode_us_per_frame = 1e6 * e_s / frames;
    c.decode_us_per_frame = 1e6 * d_s / frames;
    encode_s += e_s;
    decode_s += d_s;
    BenchClip& t = summary.total;
    t.frames += c.frames;
    t.raw_f32_bytes += c.raw_f32_bytes;
    t.stored_bytes += c.stored_bytes;
    t.d = std::max(t.d, c.d);
    t.max_err = std::max(t.max_err, c.max_err);
    t.metric_max_err = std::max(t.metric_max_err, c.metric_max_err);
    t.metric_max_err_cm = std::max(t.metric_max_err_cm, c.metric_max_err_cm);
    t.shell_distance = std::max(t.shell_distance, c.shell_distance);
    t.shell_distance_cm = std::max(t.shell_distance_cm, c.shell_distance_cm);
    t.mean_err += c.mean_err * c.frames;
    summary.clips.push_back(std::move(c));
  }
  BenchClip& t = summary.total;
  if (t.frames > 0) {
    t.mean_err /= static_cast<double>(t.frames);
    t.encode_us_per_frame = 1e6 * encode_s / t.frames;
    t.decode_us_per_frame = 1e6 * decode_s / t.frames;
  }
  t.ratio = t.stored_bytes > 0 ? static_cast<double>(t.raw_f32_bytes) / t.stored_bytes : 0.0;
  return summary;
}

}  // namespace mocarc::service
