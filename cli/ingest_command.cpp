// mocarc ingest [--db FILE] [--collection NAME] [--units U] [--tolerance T] [--shell-distance S]
//               [--target-distortion D] [--codec pga|reference] [--shared-models on|off]
//               [--jobs N] [--replace] PATH...
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>

#include "command.h"
#include "progress_bar.h"
#include "service/ingest.h"

namespace mocarc::cli {

namespace {

struct IngestArgs {
  std::string db;
  std::string collection = "default";
  std::string units;
  std::string tolerance;
  std::string distortion;
  std::string shell_distance;
  std::string codec = "pga";
  std::string shared_models = "on";
  std::string asf;
  int jobs = 0;
  std::int64_t claim_lease_s = 600;
  bool replace = false;
  bool json = false;
  std::vector<std::string> paths;
};

const char* outcome_name(service::IngestOutcome o) {
  switch (o) {
    case service::IngestOutcome::kArchived:
      return "archived";
    case service::IngestOutcome::kReplaced:
      return "replaced";
    case service::IngestOutcome::kUnchanged:
      return "unchanged";
    case service::IngestOutcome::kClaimedElsewhere:
      return "claimed by another worker";
    case service::IngestOutcome::kFailed:
      return "failed";
  }
  return "?";
}

// "; units cmu (detected)", or per unit with its clips where they differ
// ("; units detected: cmu 2 clips, cm 1 clip; source units 1 clip"). Clips archived in this run
// only; empty when there are none.
std::string units_summary(const service::IngestSummary& s) {
  std::map<std::pair<bool, std::string>, int> counts;  // (detected, unit) -> clips
  for (const auto& f : s.files) {
    if (f.outcome == service::IngestOutcome::kArchived ||
        f.outcome == service::IngestOutcome::kReplaced) {
      ++counts[{f.units_detected, f.units}];
    }
  }
  auto how = [](bool detected, const std::string& unit) -> std::string {
    if (unit.empty()) return "source units";
    return unit + (detected ? " (detected)" : " (declared)");
  };
  if (counts.empty()) return "";
  if (counts.size() == 1)
    return "; units " + how(counts.begin()->first.first, counts.begin()->first.second);
  std::string text = "; units";
  const char* separator = " ";
  for (const auto& [key, clips] : counts) {
    text += separator + how(key.first, key.second) + " " + std::to_string(clips) +
            (clips == 1 ? " clip" : " clips");
    separator = ", ";
  }
  return text;
}

int run_ingest(const IngestArgs& args, Io& io) {
  service::IngestOptions options;
  options.collection = args.collection;
  options.units = args.units;
  options.codec = args.codec;
  options.replace = args.replace;
  options.jobs = args.jobs;
  options.claim_lease_s = args.claim_lease_s;
  options.shared_models = args.shared_models == "on";
  if (!args.asf.empty()) options.asf = args.asf;
  auto target =
      service::TargetSpec::parse_options(args.tolerance, args.distortion, args.shell_distance);
  if (!target) return fail(io, target.error());
  options.target = *target;
  if (Status st = options.validate(); !st) return fail(io, st.error());

  auto archive = open_archive(args.db, /*create=*/true);
  if (!archive) return fail(io, archive.error());

  // The bar goes to stderr on a terminal only (so also with --json, whose object is on stdout),
  // redrawn at most ten times a second.
  service::ProgressCallback progress;
  if (io.err_is_terminal) {
    progress = [&io, last_drawn = -1.0](const service::IngestProgress& p) mutable {
      if (p.done < p.total && last_drawn >= 0 && p.seconds - last_drawn < 0.1) return;
      last_drawn = p.seconds;
      // \r and erase to the end of the line: the new line may be shorter than the old one.
      io.err << '\r' << ingest_progress_line(p) << "\x1b[K" << std::flush;
    };
  }
  const service::IngestSummary s = service::ingest(**archive, args.paths, options, progress);
  if (!s.error.empty()) return fail(io, make_error(ErrorCode::kCorrupt, s.error));
  if (progress) io.err << '\n';
  for (const auto& f : s.files) {
    if (!f.warning.empty()) io.err << "mocarc: warning: " << f.warning << '\n';
    for (const std::string& note : f.notes) io.err << "mocarc: " << note << '\n';
    if (f.outcome == service::IngestOutcome::kFailed) io.err << "mocarc: " << f.reason << '\n';
  }
  int replaced = 0;
  nlohmann::json failures = nlohmann::json::array();
  for (const auto& f : s.files) {
    if (f.outcome == service::IngestOutcome::kReplaced) ++replaced;
    if (f.outcome == service::IngestOutcome::kFailed) {
      failures.push_back({{"name", f.name}, {"path", f.path}, {"reason", f.reason}});
    }
  }
  const double frames_per_second = s.seconds > 0 ? s.frames / s.seconds : 0.0;
  const double ratio =
      s.stored_bytes > 0 ? static_cast<double>(s.raw_f32_bytes) / s.stored_bytes : 0.0;
  if (args.json) {
    nlohmann::json files = nlohmann::json::array();
    for (const auto& f : s.files) {
      nlohmann::json j = {{"name", f.name},
                          {"path", f.path},
                          {"outcome", outcome_name(f.outcome)},
                          {"frames", f.frames},
                          {"stored_bytes", f.stored_bytes}};
      if (f.outcome == service::IngestOutcome::kFailed) j["reason"] = f.reason;
      if (!f.warning.empty()) j["warning"] = f.warning;
      if (!f.notes.empty()) j["notes"] = f.notes;
      if (f.outcome == service::IngestOutcome::kArchived ||
          f.outcome == service::IngestOutcome::kReplaced) {
        j["max_err"] = f.max_err;
        j["d"] = f.distortion;
        j["shell_distance"] = f.shell_distance;
        j["metric_max_err"] = f.metric_max_err;
        j["units"] = f.units;
        j["units_detected"] = f.units_detected;
      }
      files.push_back(std::move(j));
    }
    io.out << nlohmann::json{{"clips", s.files.size()},
                             {"archived", s.archived},
                             {"replaced", replaced},
                             {"unchanged", s.unchanged},
                             {"claimed_elsewhere", s.claimed_elsewhere},
                             {"failed", s.failed},
                             {"frames", s.frames},
                             {"seconds", s.seconds},
                             {"frames_per_second", frames_per_second},
                             {"raw_f32_bytes", s.raw_f32_bytes},
                             {"stored_bytes", s.stored_bytes},
                             {"ratio", ratio},
                             {"failures", failures},
                             {"files", files}}
                  .dump(2, ' ', false, nlohmann::json::error_handler_t::replace)
           << '\n';
  } else {
    char line[256];
    const std::string replaced_text =
        replaced > 0 ? std::to_string(replaced) + " replaced, " : std::string();
    std::snprintf(line, sizeof line,
                  "ingest: %d archived (%s%lld frames), %d unchanged, %d failed in %.2f s"
                  " (%.0f frames/s)",
                  s.archived, replaced_text.c_str(), static_cast<long long>(s.frames), s.unchanged,
                  s.failed, s.seconds, frames_per_second);
    io.out << line;
    if (s.claimed_elsewhere > 0) io.out << "; " << s.claimed_elsewhere << " taken by other workers";
    if (s.stored_bytes > 0) {
      std::snprintf(line, sizeof line, "; ratio 1:%.1f", ratio);
      io.out << line;
    }
    io.out << units_summary(s) << '\n';
  }
  return s.failed > 0 ? kExitPartial : kExitOk;
}

}  // namespace

CommandBody setup_ingest(CLI::App& app) {
  auto args = std::make_shared<IngestArgs>();
  CLI::App* sub =
      app.add_subcommand("ingest", "archive BVH files and ASF/AMC pairs (files or folders)");
  add_db_option(*sub, args->db);
  sub->add_option("--collection", args->collection, "collection the clips join")
      ->capture_default_str();
  sub->add_option("--units", args->units,
                  "length unit of the files: cm, mm, m, in or cmu (default: detected from the "
                  "skeleton's size)")
      ->check(CLI::IsMember({"cm", "mm", "m", "in", "cmu"}));
  sub->add_option("--tolerance", args->tolerance,
                  "max error on every frame, in source units or with a unit (1cm) when --units "
                  "is given (default: 0.01 source units on joint positions, or 0.01cm on a 3cm "
                  "shell when --units is given)");
  sub->add_option("--shell-distance", args->shell_distance,
                  "the tolerance's metric: ACL's shell at this distance, along each joint's "
                  "axes (default 3cm when --units is given; 0: joint positions)");
  sub->add_option("--target-distortion", args->distortion,
                  "max distortion d per clip (percent; with --tolerance: both hold)");
  sub->add_option("--codec", args->codec, "codec")
      ->check(CLI::IsMember({"reference", "pga"}))
      ->capture_default_str();
  sub->add_option("--shared-models", args->shared_models,
                  "share pose models across clips (pga codec)")
      ->check(CLI::IsMember({"on", "off"}));
  sub->add_option("--jobs", args->jobs, "parallel encoders (default: the machine's cores)")
      ->check(CLI::Range(1, 256));
  sub->add_option("--claim-lease", args->claim_lease_s,
                  "seconds a worker sharing the archive holds a clip it encodes (then another"
                  " worker may take it)")
      ->check(CLI::Range(1, 86400))
      ->capture_default_str();
  sub->add_option("--asf", args->asf, "the .asf skeleton for every .amc file");
  sub->add_flag("--replace", args->replace, "replace clips whose source changed");
  sub->add_flag("--json", args->json, "print the summary as JSON");
  sub->add_option("PATH", args->paths, "files or folders")->required();
  return [args](Io& io) { return run_ingest(*args, io); };
}

}  // namespace mocarc::cli
