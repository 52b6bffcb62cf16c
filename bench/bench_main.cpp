// mocarc_bench: figures for docs/performance.md. Prints one JSON object per measure.
//   mocarc_bench [CORPUS_DIR]   (default ../shared/corpus)
// BVH parse MB/s (one core), FK frames/s (one core), reference encode and decode frames/s (one
// core), and ingest frames/s of the whole folder with the default jobs.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "codec/codec.h"
#include "io/bvh_reader.h"
#include "io/file_text.h"
#include "motion/kinematics.h"
#include "service/ingest.h"
#include "store/archive.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::vector<fs::path> bvh_files(const fs::path& root) {
  std::vector<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_regular_file() && e.path().extension() == ".bvh") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace mocarc;
  const fs::path corpus = argc > 1 ? argv[1] : "../shared/corpus";
  if (!fs::is_directory(corpus)) {
    std::fprintf(stderr, "mocarc_bench: no corpus at %s\n", corpus.c_str());
    return 2;
  }
  const std::vector<fs::path> files = bvh_files(corpus / "cmu");

  // Parse: texts already in memory, so only the parser is timed.
  std::vector<std::string> texts;
  std::size_t bytes = 0;
  for (const auto& f : files) {
    auto t = io::read_file_text(f.string());
    if (!t) return 1;
    bytes += t->size();
    texts.push_back(std::move(*t));
  }
  std::vector<io::MotionFile> motions;
  auto start = Clock::now();
  for (std::size_t i = 0; i < texts.size(); ++i) {
    auto m = io::read_bvh(texts[i], files[i].string());
    if (!m) {
      std::fprintf(stderr, "%s\n", m.error().message.c_str());
      return 1;
    }
    motions.push_back(std::move(*m));
  }
  const double parse_s = seconds_since(start);
  std::printf(
      "{\"measure\": \"bvh_parse\", \"files\": %zu, \"bytes\": %zu, \"seconds\": %.3f, "
      "\"mb_per_s\": %.1f}\n",
      files.size(), bytes, parse_s, bytes / 1e6 / parse_s);

  // Forward kinematics over every frame of every CMU clip.
  std::size_t frames = 0;
  double sink = 0.0;
  start = Clock::now();
  for (const auto& m : motions) {
    const motion::ForwardKinematics fk(m.skeleton);
    std::vector<Eigen::Vector3d> p(fk.point_count());
    for (std::size_t f = 0; f < m.clip.frame_count; ++f) {
      fk.positions(m.clip, f, p.data());
      sink += p.back().x();
    }
    frames += m.clip.frame_count;
  }
  const double fk_s = seconds_since(start);
  std::printf(
      "{\"measure\": \"fk\", \"frames\": %zu, \"seconds\": %.3f, \"frames_per_s\": %.0f, "
      "\"checksum\": %.3g}\n",
      frames, fk_s, frames / fk_s, sink);

  // Reference codec on one thread, tolerance 0.01 source units: encode (rate control
  // included) and full decode.
  const auto codec = codec::make_codec("reference");
  const codec::ErrorTarget target{codec::ErrorTargetKind::kTolerance, 0.01};
  double encode_s = 0.0, decode_s = 0.0;
  std::size_t raw = 0, stored = 0;
  for (const auto& m : motions) {
    start = Clock::now();
    auto encoded = codec->encode(m.skeleton, m.clip, target);
    encode_s += seconds_since(start);
    if (!encoded) return 1;
    std::vector<codec::BlockRef> refs;
    stored += encoded->header.size();
    for (const auto& b : encoded->blocks) {
      refs.push_back({b.stream, b.first_frame, b.frame_count, b.payload});
      stored += b.payload.size();
    }
    raw += 4 * static_cast<std::size_t>(m.source_channel_count) * m.clip.frame_count;
    start = Clock::now();
    auto decoded =
        codec->decode(m.skeleton, encoded->header, refs, m.clip.frame_count, 0, m.clip.frame_count);
    decode_s += seconds_since(start);
    if (!decoded) return 1;
  }
  std::printf(
      "{\"measure\": \"reference_codec\", \"tolerance\": 0.01, \"frames\": %zu, "
      "\"encode_frames_per_s\": %.0f, "
      "\"decode_frames_per_s\": %.0f, \"ratio\": %.2f}\n",
      frames, frames / encode_s, frames / decode_s, static_cast<double>(raw) / stored);

  // Ingest of the whole corpus into a fresh file with the default jobs.
  const fs::path db = fs::temp_directory_path() / "mocarc_bench_ingest.db";
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(db.string() + suffix);
  auto archive = store::Archive::open(db.string());
  if (!archive) return 1;
  service::IngestOptions options;
  start = Clock::now();
  const auto summary = service::ingest(**archive, {corpus.string()}, options);
  const double ingest_s = seconds_since(start);
  std::printf(
      "{\"measure\": \"ingest\", \"path\": \"%s\", \"clips\": %d, \"failed\": %d, \"frames\": "
      "%lld, "
      "\"seconds\": %.2f, \"frames_per_s\": %.0f, \"ratio\": %.2f}\n",
      corpus.c_str(), summary.archived, summary.failed, static_cast<long long>(summary.frames),
      ingest_s, summary.frames / ingest_s,
      summary.stored_bytes > 0 ? static_cast<double>(summary.raw_f32_bytes) / summary.stored_bytes
                               : 0.0);
  for (const auto& f : summary.files) {
    if (f.outcome == service::IngestOutcome::kFailed)
      std::fprintf(stderr, "failed: %s\n", f.reason.c_str());
  }
  archive->reset();
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(db.string() + suffix);
  return summary.failed == 0 ? 0 : 1;
}
