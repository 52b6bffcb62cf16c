// What the server counts, and its Prometheus text exposition (GET /metrics): requests by
// endpoint and status, a latency histogram per endpoint, bytes served, decode and render time,
// and the caches' hits and misses. Safe to update from every worker thread.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <string_view>

#include "server/lru_cache.h"

namespace mocarc::server {

// The routes, as metrics label them (a clip's name never becomes a label).
enum class Endpoint { kHealth, kMetrics, kClips, kClip, kFrames, kReport, kUpload, kOther };
inline constexpr std::size_t kEndpointCount = 8;
std::string_view endpoint_label(Endpoint endpoint);

class ServerMetrics {
 public:
  // Upper bounds of the latency histogram's buckets, in seconds (+Inf is implied).
  static constexpr std::array<double, 12> kLatencyBuckets = {
      0.00025, 0.0005, 0.001, 0.002, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 1.0, 5.0};

  // One finished request: its status, the time from routing to the last byte written, and the
  // body bytes sent.
  void record_request(Endpoint endpoint, int status, double seconds, std::uint64_t body_bytes);
  // One range decoded by the codec, and the time its export took to write.
  void record_decode(double decode_seconds, std::int64_t frames, double render_seconds);

  // The text format of https://prometheus.io/docs/instrumenting/exposition_formats/.
  std::string prometheus_text(const CacheStats& heads, const CacheStats& tiles) const;

  std::uint64_t requests(Endpoint endpoint, int status) const;

 private:
  struct PerEndpoint {
    std::map<int, std::uint64_t> by_status;
    std::array<std::uint64_t, kLatencyBuckets.size() + 1> buckets{};  // not cumulative
    double seconds_sum = 0.0;
    std::uint64_t count = 0;
    std::uint64_t body_bytes = 0;
  };
  mutable std::mutex mutex_;
  std::array<PerEndpoint, kEndpointCount> endpoints_;
  double decode_seconds_ = 0.0;
  double render_seconds_ = 0.0;
  std::uint64_t ranges_decoded_ = 0;
  std::uint64_t frames_decoded_ = 0;
};

}  // namespace mocarc::server
