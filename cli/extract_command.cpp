// mocarc extract [--db FILE] CLIP [--frames A:B] [--format bvh|csv|json|npy] [-o OUT]
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "command.h"
#include "service/clip_codec.h"
#include "service/export.h"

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
  auto payload = (*archive)->load_clip(record->id, range->first, range->count);
  if (!payload) return fail(io, payload.error());
  auto clip = service::decode_range(*payload, range->first, range->count);
  if (!clip) return fail(io, clip.error());

  if (args.output.empty() || args.output == "-") {
    service::write_export(io.out, *format, payload->skeleton, *clip, range->first);
    return io.out ? kExitOk
                  : fail(io, make_error(ErrorCode::kIo, "writing to standard output failed"));
  }
  // Written beside the target and renamed into place, so a failure leaves no half-written file.
  const std::string temp = args.output + ".partial";
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out)
      return fail(io, make_error(ErrorCode::kIo, args.output + ": cannot open for writing"));
    service::write_export(out, *format, payload->skeleton, *clip, range->first);
    out.close();
    if (!out) {
      std::remove(temp.c_str());
      return fail(io, make_error(ErrorCode::kIo, args.output + ": write failed"));
    }
  }
  std::error_code ec;
  std::filesystem::rename(temp, args.output, ec);
  if (ec) {
    std::remove(temp.c_str());
    return fail(io, make_error(ErrorCode::kIo, args.output + ": " + ec.message()));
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
