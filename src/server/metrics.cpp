#include "server/metrics.h"

#include <charconv>
#include <tuple>

namespace mocarc::server {

namespace {

void append_number(std::string& out, double value) {
  char text[32];
  const auto [end, ec] = std::to_chars(text, text + sizeof text, value);
  out.append(text, end);
}

void append_metric(std::string& out, const std::string& name, const std::string& help,
                   std::string_view type, double value) {
  out += "# HELP ";
  out += name;
  out += ' ';
  out += help;
  out += "\n# TYPE ";
  out += name;
  out += ' ';
  out += type;
  out += '\n';
  out += name;
  out += ' ';
  append_number(out, value);
  out += '\n';
}

}  // namespace

std::string_view endpoint_label(Endpoint endpoint) {
  switch (endpoint) {
    case Endpoint::kHealth:
      return "/health";
    case Endpoint::kMetrics:
      return "/metrics";
    case Endpoint::kClips:
      return "/clips";
    case Endpoint::kClip:
      return "/clips/{clip}";
    case Endpoint::kFrames:
      return "/clips/{clip}/frames";
    case Endpoint::kReport:
      return "/report";
    case Endpoint::kUpload:
      return "/collections/{collection}/clips/{name}";
    case Endpoint::kOther:
      break;
  }
  return "other";
}

void ServerMetrics::record_request(Endpoint endpoint, int status, double seconds,
                                   std::uint64_t body_bytes) {
  std::size_t bucket = 0;
  while (bucket < kLatencyBuckets.size() && seconds > kLatencyBuckets[bucket]) ++bucket;
  const std::lock_guard lock(mutex_);
  PerEndpoint& e = endpoints_[static_cast<std::size_t>(endpoint)];
  e.by_status[status] += 1;
  e.buckets[bucket] += 1;
  e.seconds_sum += seconds;
  e.count += 1;
  e.body_bytes += body_bytes;
}

void ServerMetrics::record_decode(double decode_seconds, std::int64_t frames,
                                  double render_seconds) {
  const std::lock_guard lock(mutex_);
  decode_seconds_ += decode_seconds;
  render_seconds_ += render_seconds;
  ranges_decoded_ += 1;
  frames_decoded_ += static_cast<std::uint64_t>(frames);
}

std::uint64_t ServerMetrics::requests(Endpoint endpoint, int status) const {
  const std::lock_guard lock(mutex_);
  const auto& by_status = endpoints_[static_cast<std::size_t>(endpoint)].by_status;
  const auto found = by_status.find(status);
  return found == by_status.end() ? 0 : found->second;
}

std::string ServerMetrics::prometheus_text(const CacheStats& heads, const CacheStats& tiles) const {
  std::string out;
  const std::lock_guard lock(mutex_);
  out +=
      "# HELP mocarc_http_requests_total HTTP requests answered, by endpoint and status.\n"
      "# TYPE mocarc_http_requests_total counter\n";
  for (std::size_t i = 0; i < kEndpointCount; ++i) {
    for (const auto& [status, count] : endpoints_[i].by_status) {
      out += "mocarc_http_requests_total{endpoint=\"";
      out += endpoint_label(static_cast<Endpoint>(i));
      out += "\",status=\"" + std::to_string(status) + "\"} " + std::to_string(count) + '\n';
    }
  }
  out +=
      "# HELP mocarc_http_request_duration_seconds Time from routing a request to writing its "
      "last byte.\n"
      "# TYPE mocarc_http_request_duration_seconds histogram\n";
  for (std::size_t i = 0; i < kEndpointCount; ++i) {
    const PerEndpoint& e = endpoints_[i];
    if (e.count == 0) continue;
    const std::string label =
        "endpoint=\"" + std::string(endpoint_label(static_cast<Endpoint>(i))) + "\"";
    std::uint64_t cumulative = 0;
    for (std::size_t b = 0; b <= kLatencyBuckets.size(); ++b) {
      cumulative += e.buckets[b];
      out += "mocarc_http_request_duration_seconds_bucket{" + label + ",le=\"";
      if (b < kLatencyBuckets.size()) {
        append_number(out, kLatencyBuckets[b]);
      } else {
        out += "+Inf";
      }
      out += "\"} " + std::to_string(cumulative) + '\n';
    }
    out += "mocarc_http_request_duration_seconds_sum{" + label + "} ";
    append_number(out, e.seconds_sum);
    out += "\nmocarc_http_request_duration_seconds_count{" + label + "} " +
           std::to_string(e.count) + '\n';
  }
  out +=
      "# HELP mocarc_http_response_body_bytes_total Response body bytes sent, by endpoint.\n"
      "# TYPE mocarc_http_response_body_bytes_total counter\n";
  for (std::size_t i = 0; i < kEndpointCount; ++i) {
    if (endpoints_[i].count == 0) continue;
    out += "mocarc_http_response_body_bytes_total{endpoint=\"";
    out += endpoint_label(static_cast<Endpoint>(i));
    out += "\"} " + std::to_string(endpoints_[i].body_bytes) + '\n';
  }
  append_metric(out, "mocarc_decode_seconds_total", "Time spent decoding frame ranges.", "counter",
                decode_seconds_);
  append_metric(out, "mocarc_render_seconds_total",
                "Time spent writing decoded ranges as BVH, CSV or JSON.", "counter",
                render_seconds_);
  append_metric(out, "mocarc_decoded_ranges_total", "Frame ranges decoded.", "counter",
                static_cast<double>(ranges_decoded_));
  append_metric(out, "mocarc_decoded_frames_total", "Frames decoded.", "counter",
                static_cast<double>(frames_decoded_));
  for (const auto& [cache, stats, what] :
       {std::tuple{"clip", &heads, "clip heads (header, skeleton, models)"},
        std::tuple{"tile", &tiles, "decoded tiles (the frames of one block)"}}) {
    const std::string prefix = std::string("mocarc_") + cache + "_cache_";
    append_metric(out, prefix + "hits_total", std::string("Lookups of ") + what + " that hit.",
                  "counter", static_cast<double>(stats->hits));
    append_metric(out, prefix + "misses_total", std::string("Lookups of ") + what + " that missed.",
                  "counter", static_cast<double>(stats->misses));
    append_metric(out, prefix + "evictions_total", std::string("Evicted ") + what + ".", "counter",
                  static_cast<double>(stats->evictions));
    append_metric(out, prefix + "entries", std::string("Cached ") + what + ".", "gauge",
                  static_cast<double>(stats->entries));
    append_metric(out, prefix + "bytes", "Estimated bytes the cache holds.", "gauge",
                  static_cast<double>(stats->bytes));
    append_metric(out, prefix + "capacity_bytes", "The cache's bound.", "gauge",
                  static_cast<double>(stats->capacity_bytes));
  }
  return out;
}

}  // namespace mocarc::server
