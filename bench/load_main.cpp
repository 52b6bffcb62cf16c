// mocarc_load: a load generator for `mocarc serve`, for docs/performance.md.
//   mocarc_load [--url http://127.0.0.1:8080] [--connections N] [--duration S] [--warmup S]
//               [--format json|bvh|csv|mixed] [--range-seconds S] [--pid PID] [--seed N] [--json]
// N keep-alive connections, each on its own thread, ask for ranges of --range-seconds (one
// second by default) at a random place in a random clip of the archive, as fast as the server
// answers, for a fixed time after a warm-up. Prints requests/s, latency percentiles, errors,
// bytes received and, given the server's pid, its resident memory before and after.
#include <httplib.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

struct Options {
  std::string url = "http://127.0.0.1:8080";
  int connections = 2;
  double duration_s = 60;
  double warmup_s = 5;
  std::string format = "json";
  double range_seconds = 1.0;
  long pid = 0;
  unsigned seed = 1;
  bool json = false;
};

struct ClipInfo {
  std::int64_t id = 0;
  std::int64_t frames = 0;
  double fps = 0;
};

struct WorkerResult {
  std::vector<double> latencies_ms;
  std::uint64_t errors = 0;
  std::uint64_t bytes = 0;
  std::string first_error;
};

[[noreturn]] void usage(const std::string& message) {
  std::fprintf(stderr,
               "mocarc_load: %s\nusage: mocarc_load [--url URL] [--connections N] [--duration S] "
               "[--warmup S] [--format json|bvh|csv|mixed] [--range-seconds S] [--pid PID] "
               "[--seed N] [--json]\n",
               message.c_str());
  std::exit(2);
}

double number(const std::string& flag, const char* text) {
  char* end = nullptr;
  const double value = std::strtod(text, &end);
  if (end == text || *end != '\0' || !std::isfinite(value) || value < 0) {
    usage(flag + " '" + text + "': expected a non-negative number");
  }
  return value;
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--json") {
      o.json = true;
      continue;
    }
    if (i + 1 >= argc) usage(flag + " needs a value");
    const char* value = argv[++i];
    if (flag == "--url") {
      o.url = value;
    } else if (flag == "--connections") {
      o.connections = static_cast<int>(number(flag, value));
      if (o.connections < 1) usage("--connections must be at least 1");
    } else if (flag == "--duration") {
      o.duration_s = number(flag, value);
    } else if (flag == "--warmup") {
      o.warmup_s = number(flag, value);
    } else if (flag == "--format") {
      o.format = value;
      if (o.format != "json" && o.format != "bvh" && o.format != "csv" && o.format != "mixed") {
        usage("--format must be json, bvh, csv or mixed");
      }
    } else if (flag == "--range-seconds") {
      o.range_seconds = number(flag, value);
    } else if (flag == "--pid") {
      o.pid = static_cast<long>(number(flag, value));
    } else if (flag == "--seed") {
      o.seed = static_cast<unsigned>(number(flag, value));
    } else {
      usage("unknown option " + flag);
    }
  }
  return o;
}

// VmRSS of the process in kB, 0 when it cannot be read.
long rss_kb(long pid) {
  if (pid <= 0) return 0;
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::atol(line.c_str() + 6);
  }
  return 0;
}

double load_average() {
  double load[1] = {0};
  return getloadavg(load, 1) == 1 ? load[0] : -1;
}

// CPU seconds (user + system) the process has used, -1 when it cannot be read.
double cpu_seconds(long pid) {
  if (pid <= 0) return -1;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const std::size_t close = text.rfind(')');  // the command name may hold spaces
  if (close == std::string::npos) return -1;
  std::istringstream fields(text.substr(close + 2));
  std::string field;
  double ticks = 0;
  for (int i = 3; i <= 15 && fields >> field; ++i) {
    if (i == 14 || i == 15) ticks += std::atof(field.c_str());  // utime, stime
  }
  return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
}

double own_cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_utime.tv_sec + usage.ru_stime.tv_sec +
         1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

std::vector<ClipInfo> list_clips(const std::string& url) {
  httplib::Client client(url);
  client.set_read_timeout(30, 0);
  auto res = client.Get("/clips");
  if (!res || res->status != 200) {
    std::fprintf(
        stderr, "mocarc_load: GET %s/clips failed: %s\n", url.c_str(),
        res ? std::to_string(res->status).c_str() : httplib::to_string(res.error()).c_str());
    std::exit(1);
  }
  std::vector<ClipInfo> clips;
  const nlohmann::json listed = nlohmann::json::parse(res->body);
  for (const auto& c : listed["clips"]) {
    ClipInfo info{c["id"].get<std::int64_t>(), c["frames"].get<std::int64_t>(),
                  c["fps"].get<double>()};
    if (info.frames > 0) clips.push_back(info);
  }
  if (clips.empty()) {
    std::fprintf(stderr, "mocarc_load: the archive at %s has no clips\n", url.c_str());
    std::exit(1);
  }
  return clips;
}

// Requests until `stop`; latencies are kept only while `measuring`.
void worker(const Options& o, const std::vector<ClipInfo>& clips, unsigned seed,
            const std::atomic<bool>& measuring, const std::atomic<bool>& stop,
            WorkerResult& result) {
  httplib::Client client(o.url);
  client.set_keep_alive(true);
  client.set_read_timeout(30, 0);
  std::mt19937_64 random(seed);
  const char* formats[] = {"json", "bvh"};
  std::uint64_t n = 0;
  while (!stop) {
    const ClipInfo& clip = clips[random() % clips.size()];
    const std::int64_t length =
        std::clamp<std::int64_t>(std::llround(clip.fps * o.range_seconds), 1, clip.frames);
    const std::int64_t from =
        static_cast<std::int64_t>(random() % static_cast<std::uint64_t>(clip.frames - length + 1));
    const std::string format = o.format == "mixed" ? formats[n % 2] : o.format;
    const std::string path = "/clips/" + std::to_string(clip.id) +
                             "/frames?from=" + std::to_string(from) +
                             "&to=" + std::to_string(from + length) + "&format=" + format;
    const bool measured = measuring;
    const auto start = Clock::now();
    auto res = client.Get(path.c_str());
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
    ++n;
    const bool ok = res && res->status == 200 && !res->body.empty();
    if (!ok && result.errors++ == 0) {  // warm-up errors count too
      result.first_error = path + ": " +
                           (res ? "HTTP " + std::to_string(res->status) + " " + res->body
                                : httplib::to_string(res.error()));
    }
    if (!measured) continue;
    result.latencies_ms.push_back(ms);
    if (!ok) continue;
    result.bytes += res->body.size();
  }
}

double percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0;
  const std::size_t i = static_cast<std::size_t>(std::ceil(p * sorted.size())) - 1;
  return sorted[std::min(i, sorted.size() - 1)];
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  const std::vector<ClipInfo> clips = list_clips(o.url);
  const long rss_start = rss_kb(o.pid);

  std::atomic<bool> measuring{false}, stop{false};
  std::vector<WorkerResult> results(static_cast<std::size_t>(o.connections));
  std::vector<std::thread> threads;
  for (int c = 0; c < o.connections; ++c) {
    threads.emplace_back(worker, std::cref(o), std::cref(clips), o.seed * 1000u + c,
                         std::cref(measuring), std::cref(stop), std::ref(results[c]));
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(o.warmup_s));
  const long rss_warm = rss_kb(o.pid);
  long rss_max = rss_warm;
  measuring = true;
  const double server_cpu_start = cpu_seconds(o.pid);
  const double client_cpu_start = own_cpu_seconds();
  const auto start = Clock::now();
  const auto end = start + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(o.duration_s));
  while (Clock::now() < end) {
    std::this_thread::sleep_for(
        std::min<Clock::duration>(std::chrono::milliseconds(500), end - Clock::now()));
    rss_max = std::max(rss_max, rss_kb(o.pid));
  }
  measuring = false;
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  const double server_cpu = cpu_seconds(o.pid) - server_cpu_start;
  const double client_cpu = own_cpu_seconds() - client_cpu_start;
  stop = true;
  for (auto& t : threads) t.join();
  const long rss_end = rss_kb(o.pid);

  std::vector<double> all;
  std::uint64_t errors = 0, bytes = 0;
  std::string first_error;
  for (const auto& r : results) {
    all.insert(all.end(), r.latencies_ms.begin(), r.latencies_ms.end());
    errors += r.errors;
    bytes += r.bytes;
    if (first_error.empty()) first_error = r.first_error;
  }
  std::sort(all.begin(), all.end());
  const double rps = all.size() / elapsed;
  nlohmann::json report = {
      {"url", o.url},
      {"clips", clips.size()},
      {"connections", o.connections},
      {"format", o.format},
      {"range_seconds", o.range_seconds},
      {"duration_s", elapsed},
      {"requests", all.size()},
      {"requests_per_s", rps},
      {"p50_ms", percentile(all, 0.50)},
      {"p90_ms", percentile(all, 0.90)},
      {"p99_ms", percentile(all, 0.99)},
      {"max_ms", all.empty() ? 0.0 : all.back()},
      {"errors", errors},
      {"mb_per_s", bytes / elapsed / 1e6},
      {"client_cpu_us_per_request", all.empty() ? 0.0 : 1e6 * client_cpu / all.size()},
      {"server_cpu_us_per_request",
       all.empty() || o.pid <= 0 ? 0.0 : 1e6 * server_cpu / all.size()},
      {"load_average_1min", load_average()},
      {"server_rss_kb",
       {{"start", rss_start}, {"after_warmup", rss_warm}, {"max", rss_max}, {"end", rss_end}}}};
  if (!first_error.empty()) report["first_error"] = first_error;
  if (o.json) {
    std::printf("%s\n", report.dump(2).c_str());
  } else {
    std::printf("%zu requests in %.1f s over %d connections (%s, %.2f s ranges of %zu clips)\n",
                all.size(), elapsed, o.connections, o.format.c_str(), o.range_seconds,
                clips.size());
    std::printf("requests/s %.0f, latency p50 %.3f ms, p90 %.3f ms, p99 %.3f ms, max %.3f ms\n",
                rps, percentile(all, 0.5), percentile(all, 0.9), percentile(all, 0.99),
                all.empty() ? 0.0 : all.back());
    std::printf("errors %llu, received %.1f MB/s\n", static_cast<unsigned long long>(errors),
                bytes / elapsed / 1e6);
    std::printf("CPU per request: client %.0f us",
                1e6 * client_cpu / std::max<std::size_t>(1, all.size()));
    if (o.pid > 0)
      std::printf(", server %.0f us", 1e6 * server_cpu / std::max<std::size_t>(1, all.size()));
    std::printf("; load average (1 min) at the end %.2f\n", load_average());
    if (o.pid > 0) {
      std::printf("server RSS kB: start %ld, after warm-up %ld, max %ld, end %ld\n", rss_start,
                  rss_warm, rss_max, rss_end);
    }
    if (!first_error.empty()) std::printf("first error: %s\n", first_error.c_str());
  }
  return errors == 0 ? 0 : 1;
}
