// mocarc extract [--db FILE] CLIP [--frames A:B] [--format bvh|csv|json|npy] [-o OUT]
#include <algorithm>
#include <optional>
#include <thread>

#include "command.h"
#include "core/allocator.h"
#include "io/output_file.h"
#include "service/clip_codec.h"
#include "service/export.h"
#include "service/range_writer.h"

namespace mocarc::cli {

namespace {

struct ExtractArgs {
  std::string db;
  std::string clip;
  std::string frames = ":";
  std::string format = "bvh";
  std::string output;
};

int run_extract(const ExtractArgs& args, Io& io) {
  auto format = service::parse_export_format(args.format);
  if (!format) return fail(io, format.error());
  auto archive = open_archive(args.db);
  if (!archive) return fail(io, archive.error());
  auto record = (*archive)->resolve_clip(args.clip);
  if (!record) return fail(io, record.error());
  auto range = service::parse_frame_range(args.frames, record->frames);
  if (!range) return fail(io, range.error());
  // Opened before the decode, so a bad -o fails before any work. A regular file (or a new name)
  // is written beside and renamed into place; a device or FIFO is written straight; a symlink's
  // target is written, not the link (io/output_file.h).
  const bool to_stdout = args.output.empty() || args.output == "-";
  std::optional<io::OutputFile> file;
  if (!to_stdout) {
    auto opened = io::OutputFile::open(args.output);
    if (!opened) return fail(io, opened.error());
    file.emplace(std::move(*opened));
  }
  auto payload = (*archive)->load_clip(record->id, range->first, range->count);
  if (!payload) return fail(io, payload.error());
  // Decoded and formatted in pieces, on as many threads as the machine has cores, from the heap
  // on huge pages (core/allocator.h).
  share_main_heap();
  std::ostream& out = file ? file->stream() : io.out;
  service::RangeWriting how;
  how.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (Status st = service::write_range(out, *format, *payload, range->first, range->count, how);
      !st) {
    return fail(io, st.error());
  }
  if (file) {
    if (Status st = file->commit(); !st) return fail(io, st.error());
  } else if (!io.out) {
    return fail(io, make_error(ErrorCode::kIo, "writing to standard output failed"));
  }
  return kExitOk;
}

}  // namespace

CommandBody setup_extract(CLI::App& app) {
  auto args = std::make_shared<ExtractArgs>();
  CLI::App* sub = app.add_subcommand("extract", "decode a clip's frame range to BVH, CSV or JSON");
  add_db_option(*sub, args->db);
  sub->add_option("CLIP", args->clip, "clip name or id")->required();
  sub->add_option("--frames", args->frames,
                  "A:B, 0-based, A inclusive, B exclusive (either may be empty)");
  sub->add_option("--format", args->format, "bvh, csv, json or npy")->capture_default_str();
  sub->add_option("-o,--output", args->output, "output file (default: standard output)");
  return [args](Io& io) { return run_extract(*args, io); };
}

}  // namespace mocarc::cli
