#include "server/access_log.h"

#include <chrono>
#include <ctime>
#include <random>

namespace mocarc::server {

Result<std::unique_ptr<AccessLog>> AccessLog::open(const std::string& where) {
  if (where.empty()) return std::unique_ptr<AccessLog>(new AccessLog(nullptr, false));
  if (where == "-") return std::unique_ptr<AccessLog>(new AccessLog(stderr, false));
  std::FILE* file = std::fopen(where.c_str(), "a");
  if (!file) {
    return make_error(ErrorCode::kIo, "serve: cannot open the access log " + where);
  }
  return std::unique_ptr<AccessLog>(new AccessLog(file, true));
}

AccessLog::~AccessLog() {
  if (file_ && owned_) std::fclose(file_);
}

std::string AccessLog::line(const AccessRecord& r) {
  const auto now = std::chrono::system_clock::now();
  const std::time_t seconds = std::chrono::system_clock::to_time_t(now);
  const auto micros = std::chrono::duration_cast<std::chrono::microseconds>(now.time_since_epoch() %
                                                                            std::chrono::seconds(1))
                          .count();
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char stamp[40];
  const std::size_t n = std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%S", &utc);
  std::snprintf(stamp + n, sizeof stamp - n, ".%06lldZ", static_cast<long long>(micros));

  std::string out;
  out.reserve(96 + r.target.size());
  out += stamp;
  out += ' ';
  out += r.client;
  out += ' ';
  out += r.method.empty() ? std::string_view("-") : r.method;
  out += ' ';
  if (r.target.empty()) out += '-';
  for (unsigned char ch : r.target) {
    if (ch > 0x20 && ch < 0x7f) {
      out += static_cast<char>(ch);
    } else {
      char escaped[4];
      std::snprintf(escaped, sizeof escaped, "%%%02X", ch);
      out += escaped;
    }
  }
  out += ' ';
  out += std::to_string(r.status);
  out += ' ';
  out += std::to_string(r.body_bytes);
  out += ' ';
  out += std::to_string(r.microseconds);
  out += "us ";
  out += r.request_id.empty() ? std::string_view("-") : r.request_id;
  return out;
}

void AccessLog::write(const AccessRecord& record) {
  if (!file_) return;
  std::string text = line(record);
  text += '\n';
  const std::lock_guard lock(mutex_);
  std::fwrite(text.data(), 1, text.size(), file_);
  std::fflush(file_);
}

RequestIds::RequestIds() : prefix_(std::random_device()()) {}

std::string RequestIds::next() {
  char text[24];
  std::snprintf(text, sizeof text, "%08x-%08llx", prefix_,
                static_cast<unsigned long long>(counter_.fetch_add(1) + 1));
  return text;
}

}  // namespace mocarc::server
