// One line per answered request, for operators (metrics.h counts; this says who and what):
//   2026-12-17T20:01:02.345678Z 127.0.0.1:51234 GET /clips/dash/frames?from=0&to=24 200 5731 412us
//   5f3a9c01-0000002a
// time (UTC), client address:port, method, target, status, body bytes sent, microseconds from
// the request's headers to its last byte, request id (also sent back as X-Request-Id). Bytes of
// the target outside printable ASCII are written %XX, so a line is always one line. Headers,
// and so tokens, are never logged. Safe to write from every thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>

#include "core/error.h"

namespace mocarc::server {

struct AccessRecord {
  std::string_view client;
  std::string_view method;
  std::string_view target;
  int status = 0;
  std::uint64_t body_bytes = 0;
  std::int64_t microseconds = 0;
  std::string_view request_id;
};

class AccessLog {
 public:
  // "" logs nothing, "-" standard error, else the file, appended to (kIo if it cannot be
  // opened).
  static Result<std::unique_ptr<AccessLog>> open(const std::string& where);
  ~AccessLog();
  AccessLog(const AccessLog&) = delete;
  AccessLog& operator=(const AccessLog&) = delete;

  bool enabled() const { return file_ != nullptr; }
  void write(const AccessRecord& record);

  static std::string line(const AccessRecord& record);  // without the newline

 private:
  AccessLog(std::FILE* file, bool owned) : file_(file), owned_(owned) {}
  std::mutex mutex_;
  std::FILE* file_;
  bool owned_;
};

// Ids unique within a run and unlikely to repeat across runs: a random prefix chosen at start,
// then a counter.
class RequestIds {
 public:
  RequestIds();
  std::string next();

 private:
  std::uint32_t prefix_;
  std::atomic<std::uint64_t> counter_{0};
};

}  // namespace mocarc::server
