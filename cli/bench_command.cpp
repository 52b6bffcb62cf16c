// mocarc bench [--tolerance T | --target-distortion D] [--codec pga|reference] [--units U] [--json]
// PATH...
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "command.h"
#include "service/bench.h"

namespace mocarc::cli {

namespace {

struct BenchArgs {
  std::string tolerance, distortion, units, codec = "pga", pga_variant = "auto";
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
                      {"encode_us_per_frame", c.encode_us_per_frame},
                      {"decode_us_per_frame", c.decode_us_per_frame}};
  if (!c.variant.empty()) j["variant"] = c.variant;
  if (!c.error.empty()) j["error"] = c.error;
  return j;
}

int run_bench(const BenchArgs& args, Io& io) {
  service::BenchOptions options;
  options.codec = args.codec;
  options.units = args.units;
  options.pga_variant = args.pga_variant;
  auto target = service::TargetSpec::parse_options(args.tolerance, args.distortion);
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
    char line[320];
    std::snprintf(line, sizeof line, "%-44s %8s %10s %9s %7s %9s %9s %8s %8s  %s\n", "clip",
                  "frames", "stored", "ratio", "d", "max_err", "mean_err", "enc_us", "dec_us",
                  "variant");
    io.out << line;
    for (const auto& c : s.clips) {
      if (!c.error.empty()) continue;
      std::snprintf(line, sizeof line,
                    "%-44s %8lld %10lld  1:%-6.1f %7.3f %9.4g %9.4g %8.1f %8.2f  %s\n",
                    c.name.c_str(), static_cast<long long>(c.frames),
                    static_cast<long long>(c.stored_bytes), c.ratio, c.d, c.max_err, c.mean_err,
                    c.encode_us_per_frame, c.decode_us_per_frame, c.variant.c_str());
      io.out << line;
    }
    const auto& t = s.total;
    std::snprintf(line, sizeof line, "%-44s %8lld %10lld  1:%-6.1f %7.3f %9.4g %9.4g %8.1f %8.2f\n",
                  "total", static_cast<long long>(t.frames), static_cast<long long>(t.stored_bytes),
                  t.ratio, t.d, t.max_err, t.mean_err, t.encode_us_per_frame,
                  t.decode_us_per_frame);
    io.out << line;
  }
  return failed > 0 ? kExitPartial : kExitOk;
}

}  // namespace

CommandBody setup_bench(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* sub =
      app.add_subcommand("bench", "encode and decode files in memory; print size, error and speed");
  auto* tol = sub->add_option("--tolerance", args->tolerance,
                              "max global joint-position error on every frame");
  sub->add_option("--target-distortion", args->distortion, "max distortion d per clip")
      ->excludes(tol);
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
