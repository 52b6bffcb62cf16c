// One client connection, from its first byte to its close, for server.cpp (Beast stays in the
// server's .cpp files and in this internal header). A connection reads one request at a time
// (pipelined ones wait in its buffer), hands it to the worker pool, and writes the answer; while
// it waits for a request it holds no thread. Limits and timeouts are those of ServerLimits.
#pragma once

#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl/context.hpp>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <unordered_map>

#include "server/access_log.h"
#include "server/access_tokens.h"
#include "server/api.h"
#include "server/server.h"
#include "server/worker_pool.h"

namespace mocarc::server {

class SessionBase {
 public:
  virtual ~SessionBase() = default;
  // From any thread: close the connection once it has no request in flight.
  virtual void drain() = 0;
};

// What every connection shares (the pools belong to the server, which outlives them).
struct SessionShared {
  SessionShared(const ServerOptions& options_in, Api& api_in, ServerMetrics& metrics_in,
                AccessLog& log_in, const AccessTokens* tokens_in, WorkerPool& requests_in,
                WorkerPool& streams_in, WorkerPool& writes_in, std::function<void()> on_drained_in)
      : options(options_in),
        api(api_in),
        metrics(metrics_in),
        log(log_in),
        tokens(tokens_in),
        requests(requests_in),
        streams(streams_in),
        writes(writes_in),
        on_drained(std::move(on_drained_in)) {}

  const ServerOptions& options;
  Api& api;
  ServerMetrics& metrics;
  AccessLog& log;
  const AccessTokens* tokens;  // null: every request is let in
  RequestIds ids;
  // Requests are answered here; streamed answers are written by their own pool, so that slow
  // readers of long ranges never hold up short requests.
  WorkerPool& requests;
  WorkerPool& streams;
  WorkerPool& writes;                      // one thread: uploads and removals, one at a time
  const std::function<void()> on_drained;  // called once draining and the last connection is gone

  std::atomic<std::size_t> connections{0};
  // Connections past --max-connections still being refused (TLS handshake, 503, lingering read).
  std::atomic<std::size_t> refusals{0};
  std::atomic<bool> draining{false};
  // Set when the drain's time is up: streams still being written give up.
  std::atomic<bool> abandoned{false};

  std::mutex sessions_mutex;
  std::unordered_map<std::uint64_t, std::weak_ptr<SessionBase>> sessions;
  std::uint64_t next_session = 0;

  void drain_all();
};

// Takes over an accepted socket: a plain connection, or TLS when `tls` is given.
void start_session(std::shared_ptr<SessionShared> shared, boost::asio::ip::tcp::socket socket,
                   boost::asio::ssl::context* tls);

// Answers a connection past the limit with a 503 and closes it; over TLS after a handshake
// bounded in time (and closed at once while too many refusals are under way).
void refuse_connection(const std::shared_ptr<SessionShared>& shared,
                       boost::asio::ip::tcp::socket socket, boost::asio::ssl::context* tls);

}  // namespace mocarc::server
