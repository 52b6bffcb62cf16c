// mocarc_decode_bench: the codec's decode alone, one thread, as issue 17's decode target asks.
//   mocarc_decode_bench UNITS TOLERANCE SHELL SECONDS FILE.bvh...
//   e.g. mocarc_decode_bench cmu 1cm 3cm 1 ../shared/corpus/cmu/02_01.bvh
// UNITS "auto" detects each file's, as ingest does.
// Encodes each file once with the pga codec, then decodes the whole clip again and again for
// SECONDS (at least three times) and prints one JSON line per clip and one for all: frames per
// second of the median decode. Under callgrind, SECONDS 0 decodes three times.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "codec/pga_codec.h"
#include "core/allocator.h"
#include "io/bvh_reader.h"
#include "service/unit_detection.h"
#include "service/units.h"

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  using namespace mocarc;
  keep_freed_memory();  // as the mocarc program does
  if (argc < 6) {
    std::fprintf(stderr, "usage: mocarc_decode_bench UNITS TOLERANCE SHELL SECONDS FILE.bvh...\n");
    return 2;
  }
  const std::string units = argv[1];
  auto spec = service::TargetSpec::parse_options(argv[2], "", argv[3]);
  if (!spec) {
    std::fprintf(stderr, "mocarc_decode_bench: %s\n", spec.error().message.c_str());
    return 2;
  }
  const double budget_s = std::atof(argv[4]);
  const codec::PgaCodec codec;
  std::size_t all_frames = 0;
  double all_seconds = 0.0;
  for (int i = 5; i < argc; ++i) {
    auto motion = io::read_bvh_file(argv[i]);
    if (!motion) {
      std::fprintf(stderr, "mocarc_decode_bench: %s\n", motion.error().message.c_str());
      return 1;
    }
    const motion::Clip& clip = motion->clip;
    const bool detect = units == "auto";
    auto target =
        spec->resolve(detect ? service::detect_units(motion->skeleton, clip).unit : units, detect);
    if (!target) {
      std::fprintf(stderr, "mocarc_decode_bench: %s: %s\n", argv[i],
                   target.error().message.c_str());
      return 2;
    }
    auto encoded = codec.encode(motion->skeleton, clip, *target);
    if (!encoded) {
      std::fprintf(stderr, "mocarc_decode_bench: %s: %s\n", argv[i],
                   encoded.error().message.c_str());
      return 1;
    }
    const auto refs = codec::block_refs(*encoded);
    const auto models = codec::model_refs(*encoded);
    std::vector<double> runs;
    const auto start = Clock::now();
    while (runs.size() < 3 || seconds_since(start) < budget_s) {
      const auto run_start = Clock::now();
      auto decoded = codec.decode(motion->skeleton, encoded->header, models, refs, clip.frame_count,
                                  0, clip.frame_count);
      runs.push_back(seconds_since(run_start));
      if (!decoded) {
        std::fprintf(stderr, "mocarc_decode_bench: %s: %s\n", argv[i],
                     decoded.error().message.c_str());
        return 1;
      }
    }
    const double s = median(runs);
    all_frames += clip.frame_count;
    all_seconds += s;
    std::printf(
        "{\"clip\": \"%s\", \"frames\": %zu, \"runs\": %zu, \"median_us_per_frame\": %.3f, "
        "\"frames_per_s\": %.0f}\n",
        argv[i], clip.frame_count, runs.size(), 1e6 * s / clip.frame_count, clip.frame_count / s);
  }
  std::printf(
      "{\"clip\": \"all\", \"frames\": %zu, \"median_us_per_frame\": %.3f, "
      "\"frames_per_s\": %.0f}\n",
      all_frames, 1e6 * all_seconds / std::max<std::size_t>(1, all_frames),
      all_frames / std::max(all_seconds, 1e-12));
  return 0;
}
