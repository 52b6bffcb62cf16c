#include "progress_bar.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace mocarc::cli {

namespace {

constexpr int kBarCells = 24;

}  // namespace

double ingest_eta_seconds(const service::IngestProgress& p) {
  double share = 0.0;
  if (p.source_bytes_total > 0) {
    share = static_cast<double>(p.source_bytes_done) / static_cast<double>(p.source_bytes_total);
  } else if (p.total > 0) {
    share = static_cast<double>(p.done) / static_cast<double>(p.total);
  }
  if (!(share > 0.0)) return -1.0;
  return p.seconds * (1.0 - share) / share;
}

std::string clock_text(double seconds) {
  const auto total = static_cast<long long>(std::llround(std::max(0.0, seconds)));
  char text[32];
  if (total >= 3600) {
    std::snprintf(text, sizeof text, "%lld:%02lld:%02lld", total / 3600, total / 60 % 60,
                  total % 60);
  } else {
    std::snprintf(text, sizeof text, "%lld:%02lld", total / 60, total % 60);
  }
  return text;
}

std::string ingest_progress_line(const service::IngestProgress& p) {
  const double share =
      p.total > 0 ? static_cast<double>(p.done) / static_cast<double>(p.total) : 1.0;
  const int filled = static_cast<int>(std::floor(share * kBarCells));
  std::string line = "[" + std::string(static_cast<std::size_t>(filled), '#') +
                     std::string(static_cast<std::size_t>(kBarCells - filled), '.') + "]";
  char text[160];
  std::snprintf(text, sizeof text, "  %zu/%zu clips", p.done, p.total);
  line += text;
  if (p.failed > 0) line += "  " + std::to_string(p.failed) + " failed";
  std::snprintf(text, sizeof text, "  %lld frames  %.0f frames/s", static_cast<long long>(p.frames),
                p.seconds > 0 ? static_cast<double>(p.frames) / p.seconds : 0.0);
  line += text;
  if (p.done >= p.total) {
    line += "  in " + clock_text(p.seconds);
  } else {
    const double eta = ingest_eta_seconds(p);
    line += "  ETA " + (eta < 0 ? std::string("--:--") : clock_text(eta));
  }
  return line;
}

}  // namespace mocarc::cli
