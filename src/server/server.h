// `mocarc serve`: the HTTP API (server/api.h) over one archive, on cpp-httplib's thread pool.
// Each worker thread serves one connection at a time and leases an archive connection per
// request; the caches of clip heads and decoded blocks are shared by all. httplib.h stays in
// server.cpp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "core/error.h"
#include "server/metrics.h"

namespace mocarc::server {

struct ServerOptions {
  std::string db_path;
  std::string host = "127.0.0.1";  // loopback unless told otherwise
  int port = 8080;                 // 0: an ephemeral port, see Server::port()
  int threads = 0;                 // worker threads; 0: one per core
  // Bounds of the caches (server/clip_cache.h): clip heads, and decoded tiles (0: none).
  std::size_t head_cache_bytes = std::size_t{64} << 20;
  std::size_t tile_cache_bytes = std::size_t{256} << 20;
  // Ranges of more values (frames x channels) are sent chunked as they are written, instead of
  // with a Content-Length, so that their text is never held whole in memory.
  std::int64_t stream_above_values = std::int64_t{1} << 18;
  // A folder holding the built page (web/build.mjs's output) to serve under /ui/ instead of the
  // embedded one; "" for the embedded one.
  std::string web_root;

  Status validate() const;
};

class Server {
 public:
  // Opens the archive (it must exist) and binds the listening socket; nothing is served until
  // run(). A port in use or a host that does not resolve is a kIo error.
  static Result<std::unique_ptr<Server>> bind(const ServerOptions& options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  const std::string& host() const;
  int port() const;  // the bound port, also when 0 was asked for
  int threads() const;
  std::string url() const;  // "http://127.0.0.1:8080"

  // Serves until stop(); returns once the workers have finished their connections.
  void run();
  // From any thread, before or during run(); run() then returns (at once if it has not begun).
  void stop();

  const ServerMetrics& metrics() const;

 private:
  struct Impl;
  explicit Server(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace mocarc::server
