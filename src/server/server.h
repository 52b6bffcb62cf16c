// `mocarc serve`: the HTTP API (server/api.h) over one archive, on Boost.Beast. A few I/O
// threads hold every connection (an idle keep-alive connection costs a socket and a buffer, no
// thread); requests are answered on a bounded pool of workers, and long ranges are written by
// stream workers as the client takes them. The caches of clip heads and decoded tiles are
// shared by all. Beast and OpenSSL stay in the server's .cpp files.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "core/error.h"
#include "server/metrics.h"

namespace mocarc::server {

struct ServerLimits {
  // The request line and headers together; past it, 431 and the connection is closed.
  std::size_t max_header_bytes = 16 * 1024;
  // From a request's first byte to the end of its headers; a slower client is cut off.
  std::chrono::milliseconds header_timeout{10'000};
  // How long a keep-alive connection may wait for its next request.
  std::chrono::milliseconds idle_timeout{30'000};
  // How long one write to a client may take (a client that stops reading is cut off).
  std::chrono::milliseconds write_timeout{30'000};
  // Connections open at once; past it, new ones get a 503 and are closed.
  std::size_t max_connections = 10'000;
  // An upload's body (PUT); past it, 413.
  std::size_t max_body_bytes = std::size_t{256} << 20;
  // The most values (frames x channels) one range may hold; past it, 413.
  std::int64_t max_range_values = std::int64_t{1} << 31;
  // How long SIGTERM waits for requests in flight before it closes what is left.
  std::chrono::milliseconds drain_timeout{10'000};
};

struct ServerOptions {
  std::string db_path;
  std::string host = "127.0.0.1";  // loopback unless told otherwise
  int port = 8080;                 // 0: an ephemeral port, see Server::port()
  int threads = 0;                 // I/O threads; 0: one per core
  int workers = 0;                 // threads answering requests; 0: one per core
  // Requests answered on the I/O threads rather than handed to a worker: /health, /metrics, the
  // page's files, and ranges of at most this many frames (0: every request goes to a worker).
  // Handing them over costs more than answering them (docs/architecture.md, "Serving").
  std::int64_t inline_frames = 128;
  // Bounds of the caches (server/clip_cache.h): clip heads, and decoded tiles (0: none).
  std::size_t head_cache_bytes = std::size_t{64} << 20;
  std::size_t tile_cache_bytes = std::size_t{256} << 20;
  // Ranges of more values (frames x channels) are sent chunked as they are written, instead of
  // with a Content-Length, so that their text is never held whole in memory.
  std::int64_t stream_above_values = std::int64_t{1} << 18;
  // A folder holding the built page (web/build.mjs's output) to serve under /ui/ instead of the
  // embedded one; "" for the embedded one.
  std::string web_root;
  ServerLimits limits;
  // "": no access log; "-": standard error; else a file appended to.
  std::string access_log;
  // Access tokens (server/access_tokens.h); "" with no_auth: everyone may read and write.
  std::string tokens_path;
  bool no_auth = false;       // allows a non-loopback host without tokens, on purpose
  bool open_metrics = false;  // /metrics without a token
  // HTTPS when both are given (PEM files).
  std::string tls_cert_path;
  std::string tls_key_path;

  Status validate() const;
};

class Server {
 public:
  // Opens the archive (it must exist), reads the tokens and the certificate, and binds the
  // listening socket; nothing is served until run(). A port in use or a host that does not
  // resolve is a kIo error.
  static Result<std::unique_ptr<Server>> bind(const ServerOptions& options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  const std::string& host() const;
  int port() const;  // the bound port, also when 0 was asked for
  int threads() const;
  std::string url() const;  // "http://127.0.0.1:8080", or https

  // Serves until stop(); returns once the requests in flight have been answered (or the drain
  // timeout has passed).
  void run();
  // From any thread, before or during run(): no new connections, idle ones are closed, those in
  // flight finish their answer; run() then returns (at once if it has not begun).
  void stop();

  const ServerMetrics& metrics() const;

 private:
  struct Impl;
  explicit Server(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace mocarc::server
