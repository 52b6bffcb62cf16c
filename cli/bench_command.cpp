// mocarc bench [--tolerance T] [--shell-distance S] [--target-distortion D]
//              [--codec pga|reference] [--units U] [--json] PATH...
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "command.h"
#include "service/bench.h"

namespace mocarc::cli {

namespace {

struct BenchArgs {
  std::string tolerance, distortion, shell_distance, units, codec = "pga", pga_variant = "auto";
  bool json = false;
  std::vector<std::string> paths;
};

nlohmann::json to_json(const service::BenchClip& c) {
  auto finite = [](double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
  };
  nlohmann::json j = {{"name", c.name},
                      {"frames", c.frames},
                      {"fps", c.fps},
                      {"raw_f32_bytes", c.raw_f32_bytes},
                      {"stored_bytes", c.stored_bytes},
                      {"ratio", c.ratio},
                      {"d", finite(c.d)},
                      {"max_err", c.max_err},
                      {"mean_err", c.mean_err},
                      {"shell_distance", c.shell_distance},
                      {"metric_max_err", finite(c.metric_max_err)},
                      {"encode_us_per_frame", c.encode_us_per_frame},
                      {"decode_us_per_frame", c.decode_us_per_frame}};
  if (c.shell_distance_cm >= 0) {
    j["shell_distance_cm"] = c.shell_distance_cm;
    j["metric_max_err_cm"] = finite(c.metric_max_err_cm);
  }
  if (!c.variant.empty()) j["variant"] = c.variant;
  if (!c.error.empty()) j["error"] = c.error;
  return j;
}

int run_bench(const BenchArgs& args, Io& io) {
  service::BenchOptions options;
  options.codec = args.codec;
  options.units = args.units;
  options.pga_variant = args.pga_variant;
  auto target =
      service::TargetSpec::parse_options(args.tolerance, args.distortion, args.shell_distance);
  if (!target) return fail(io, target.error());
  options.target = *target;
  const service::BenchSummary s = service::run_bench(args.paths, options);
  int failed = 0;
  for (const auto& c : s.clips) {
    if (!c.error.empty()) {
      ++failed;
      io.err << "mocarc: " << c.name << ": " << c.error << '\n';
    }
  }
  if (args.json) {
    nlohmann::json clips = nlohmann::json::array();
    for (const auto& c : s.clips) clips.push_back(to_json(c));
    io.out << nlohmann::json{{"clips", clips}, {"total", to_json(s.total)}}.dump(
                  2, ' ', false, nlohmann::json::error_handler_t::replace)
           << '\n';
  } else {
    // shell: the tolerance's shell distance (source units; 0: joint positions), shell_err the
    // largest error on it.
    char line[360];
    std::snprintf(line, sizeof line, "%-44s %8s %10s %9s %7s %9s %9s %7s %9s %8s %8s  %s\n", "clip",
                  "frames", "stored", "ratio", "d", "max_err", "mean_err", "shell", "shell_err",
                  "enc_us", "dec_us", "variant");
    io.out << line;
    auto print = [&](const service::BenchClip& c) {
      std::snprintf(line, sizeof line,
                    "%-44s %8lld %10lld  1:%-6.1f %7.3f %9.4g %9.4g %7.4g %9.4g %8.1f %8.2f  %s\n",
                    c.name.c_str(), static_cast<long long>(c.frames),
                    static_cast<long long>(c.stored_bytes), c.ratio, c.d, c.max_err, c.mean_err,
                    c.shell_distance, c.shell_distance > 0 ? c.metric_max_err : 0.0,
                    c.encode_us_per_frame, c.decode_us_per_frame, c.variant.c_str());
      io.out << line;
    };
    for (const auto& c : s.clips) {
      if (c.error.empty()) print(c);
    }
    print(s.total);
  }
  return failed > 0 ? kExitPartial : kExitOk;
}

}  // namespace

CommandBody setup_bench(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* sub =
      app.add_subcommand("bench", "encode and decode files in memory; print size, error and speed");
  sub->add_option("--tolerance", args->tolerance,
                  "max error on every frame (on a 3 cm shell where --units is given)");
  sub->add_option("--shell-distance", args->shell_distance,
                  "the tolerance's metric: ACL's shell at this distance (0: joint positions)");
  sub->add_option("--target-distortion", args->distortion,
                  "max distortion d per clip (with --tolerance: both hold)");
  sub->add_option("--codec", args->codec, "codec")
      ->check(CLI::IsMember({"reference", "pga"}))
      ->capture_default_str();
  sub->add_option("--units", args->units, "length unit of the files")
      ->check(CLI::IsMember({"cm", "mm", "m", "in", "cmu"}));
  sub->add_option("--pga-variant", args->pga_variant,
                  "pga: auto, coefficients, or ik (the paper's IK decoding)")
      ->check(CLI::IsMember({"auto", "coefficients", "ik"}))
      ->capture_default_str();
  sub->add_flag("--json", args->json, "print JSON");
  sub->add_option("PATH", args->paths, "files or folders")->required();
  return [args](Io& io) { return run_bench(*args, io); };
}

}  // namespace mocarc::cli
