#include "server/server.h"

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/ssl/context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "server/access_log.h"
#include "server/access_tokens.h"
#include "server/api.h"
#include "server/archive_pool.h"
#include "server/clip_cache.h"
#include "server/clip_writer.h"
#include "server/http_session.h"

namespace mocarc::server {

namespace {

namespace net = boost::asio;
using tcp = net::ip::tcp;

int cores() { return std::max(1, static_cast<int>(std::thread::hardware_concurrency())); }

// 127.0.0.0/8, ::1 and "localhost": the only hosts served without tokens unless --no-auth.
bool is_loopback(const std::string& host) {
  if (host == "localhost") return true;
  boost::system::error_code ec;
  const auto address = net::ip::make_address(host, ec);
  return !ec && address.is_loopback();
}

std::string format_host(const std::string& host) {
  return host.find(':') != std::string::npos ? "[" + host + "]" : host;
}

}  // namespace

Status ServerOptions::validate() const {
  if (db_path.empty()) return make_error(ErrorCode::kUsage, "serve: no archive file given");
  if (host.empty()) return make_error(ErrorCode::kUsage, "serve: the host is empty");
  if (port < 0 || port > 65535) {
    return make_error(ErrorCode::kUsage,
                      "serve: port " + std::to_string(port) + " is not between 0 and 65535");
  }
  if (threads < 0 || threads > 1024) {
    return make_error(ErrorCode::kUsage, "serve: --threads " + std::to_string(threads) +
                                             " is not between 1 and 1024 (or 0 for one per core)");
  }
  if (workers < 0 || workers > 1024) {
    return make_error(ErrorCode::kUsage, "serve: --workers " + std::to_string(workers) +
                                             " is not between 1 and 1024 (or 0 for one per core)");
  }
  if (limits.max_header_bytes < 256) {
    return make_error(ErrorCode::kUsage, "serve: --max-header-bytes must be at least 256");
  }
  if (limits.max_connections < 1) {
    return make_error(ErrorCode::kUsage, "serve: --max-connections must be at least 1");
  }
  if (tls_cert_path.empty() != tls_key_path.empty()) {
    return make_error(ErrorCode::kUsage, "serve: --tls-cert and --tls-key go together");
  }
  if (tokens_path.empty() && !no_auth && !is_loopback(host)) {
    return make_error(ErrorCode::kUsage,
                      "serve: refusing to serve " + host +
                          " without access tokens: anyone who can reach it could read and "
                          "change the archive. Give --tokens FILE, or --no-auth to do so on "
                          "purpose");
  }
  return Status::success();
}

struct Server::Impl {
  Impl(ServerOptions options_in, std::unique_ptr<ArchivePool> pool)
      : options(std::move(options_in)),
        archives(std::move(pool)),
        heads(options.head_cache_bytes),
        tiles(options.tile_cache_bytes),
        api(*archives, heads, tiles, metrics, options.stream_above_values,
            options.limits.max_range_values),
        io_threads(options.threads > 0 ? options.threads : cores()),
        acceptor(io) {
    if (!options.web_root.empty()) api.serve_web_from(options.web_root);
  }

  void accept();
  void begin_drain();

  ServerOptions options;
  std::unique_ptr<ArchivePool> archives;
  ClipCache heads;
  TileCache tiles;
  ServerMetrics metrics;
  Api api;
  std::unique_ptr<ClipWriter> writer;
  std::unique_ptr<AccessLog> log;
  std::optional<AccessTokens> tokens;
  std::optional<net::ssl::context> tls;
  int io_threads;
  int port = 0;

  // Destroyed in the reverse order: the pools finish their tasks (which post to the context)
  // and join first; the context then lets go of the connections it still holds.
  net::io_context io;
  tcp::acceptor acceptor;
  std::optional<net::steady_timer> drain_deadline;
  std::optional<WorkerPool> requests;
  std::optional<WorkerPool> streams;
  std::optional<WorkerPool> writes;
  std::shared_ptr<SessionShared> shared;

  std::mutex state_mutex;
  bool stop_requested = false;
  bool running = false;
};

void Server::Impl::accept() {
  acceptor.async_accept(net::make_strand(io),
                        [this](boost::system::error_code ec, tcp::socket socket) {
                          if (ec == net::error::operation_aborted || !acceptor.is_open()) return;
                          if (!ec) {
                            if (shared->connections.load() >= options.limits.max_connections) {
                              refuse_connection(shared, std::move(socket), tls ? &*tls : nullptr);
                            } else {
                              start_session(shared, std::move(socket), tls ? &*tls : nullptr);
                            }
                          }
                          // Out of file descriptors and the like: keep accepting, the next may
                          // succeed.
                          accept();
                        });
}

void Server::Impl::begin_drain() {
  boost::system::error_code ec;
  acceptor.close(ec);
  shared->draining = true;
  if (shared->connections.load() == 0) {
    io.stop();
    return;
  }
  shared->drain_all();
  drain_deadline.emplace(io, options.limits.drain_timeout);
  drain_deadline->async_wait([this](boost::system::error_code wait_ec) {
    if (wait_ec) return;
    shared->abandoned = true;
    io.stop();
  });
}

Server::Server(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Server::~Server() {
  stop();
  // Streams still being written give up; connections the context still holds are let go of
  // with it, and no longer count towards a drain.
  impl_->shared->abandoned = true;
  impl_->shared->draining = false;
}

Result<std::unique_ptr<Server>> Server::bind(const ServerOptions& options) {
  MOCARC_RETURN_IF_ERROR(options.validate());
  auto pool = ArchivePool::open(options.db_path);
  if (!pool) return pool.error();
  auto impl = std::make_unique<Impl>(options, std::move(*pool));
  auto writer = ClipWriter::open(options.db_path);
  if (!writer) return writer.error();
  impl->writer = std::move(*writer);
  impl->api.set_writer(impl->writer.get());
  auto log = AccessLog::open(options.access_log);
  if (!log) return log.error();
  impl->log = std::move(*log);
  if (!options.tokens_path.empty()) {
    auto tokens = AccessTokens::load(options.tokens_path);
    if (!tokens) return tokens.error();
    impl->tokens = std::move(*tokens);
  }
  if (!options.tls_cert_path.empty()) {
    impl->tls.emplace(net::ssl::context::tls_server);
    impl->tls->set_options(net::ssl::context::default_workarounds | net::ssl::context::no_sslv2 |
                           net::ssl::context::no_sslv3 | net::ssl::context::no_tlsv1 |
                           net::ssl::context::no_tlsv1_1);
    boost::system::error_code ec;
    impl->tls->use_certificate_chain_file(options.tls_cert_path, ec);
    if (ec) {
      return make_error(
          ErrorCode::kInvalidInput,
          options.tls_cert_path + ": not a PEM certificate chain (" + ec.message() + ")");
    }
    impl->tls->use_private_key_file(options.tls_key_path, net::ssl::context::pem, ec);
    if (ec) {
      return make_error(ErrorCode::kInvalidInput, options.tls_key_path +
                                                      ": not a PEM private key for the "
                                                      "certificate (" +
                                                      ec.message() + ")");
    }
  }
  const int workers = options.workers > 0 ? options.workers : cores();
  impl->requests.emplace(workers);
  impl->streams.emplace(std::max(2, workers / 2));
  impl->writes.emplace(1);
  impl->shared = std::make_shared<SessionShared>(
      impl->options, impl->api, impl->metrics, *impl->log, impl->tokens ? &*impl->tokens : nullptr,
      *impl->requests, *impl->streams, *impl->writes, [io = &impl->io] { io->stop(); });

  const std::string where = format_host(options.host) + ":" + std::to_string(options.port);
  boost::system::error_code ec;
  tcp::resolver resolver(impl->io);
  const auto found = resolver.resolve(options.host, std::to_string(options.port),
                                      tcp::resolver::passive | tcp::resolver::numeric_service, ec);
  if (ec || found.empty()) {
    return make_error(ErrorCode::kIo, "serve: cannot listen on " + options.host +
                                          " (not an address of this machine?)");
  }
  const tcp::endpoint endpoint = found.begin()->endpoint();
  impl->acceptor.open(endpoint.protocol(), ec);
  // SO_REUSEADDR allows a quick restart and still refuses a port in use (unlike SO_REUSEPORT).
  if (!ec) impl->acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) impl->acceptor.bind(endpoint, ec);
  if (!ec) impl->acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) {
    return make_error(ErrorCode::kIo, "serve: cannot listen on " + where + " (" + ec.message() +
                                          ": port in use, or not an address of this machine?)");
  }
  impl->port = impl->acceptor.local_endpoint().port();
  return std::unique_ptr<Server>(new Server(std::move(impl)));
}

const std::string& Server::host() const { return impl_->options.host; }
int Server::port() const { return impl_->port; }
int Server::threads() const { return impl_->io_threads; }

std::string Server::url() const {
  return std::string(impl_->tls ? "https://" : "http://") + format_host(impl_->options.host) + ":" +
         std::to_string(impl_->port);
}

void Server::run() {
  {
    const std::lock_guard lock(impl_->state_mutex);
    if (impl_->stop_requested || impl_->running) return;
    impl_->running = true;
  }
  // Kept until stop(): a request on a worker is no work of the context's, yet it must stay up.
  const auto busy = net::make_work_guard(impl_->io);
  impl_->accept();
  std::vector<std::thread> threads;
  for (int i = 1; i < impl_->io_threads; ++i) threads.emplace_back([this] { impl_->io.run(); });
  impl_->io.run();
  for (std::thread& t : threads) t.join();
}

void Server::stop() {
  const std::lock_guard lock(impl_->state_mutex);
  if (impl_->stop_requested) return;
  impl_->stop_requested = true;
  if (impl_->running) net::post(impl_->io, [impl = impl_.get()] { impl->begin_drain(); });
}

const ServerMetrics& Server::metrics() const { return impl_->metrics; }

}  // namespace mocarc::server
