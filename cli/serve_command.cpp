// mocarc serve [--db FILE] [--host 127.0.0.1] [--port 8080] [--threads N] [--workers N]
//              [--inline-frames N]
//              [--head-cache-mb M] [--frame-cache-mb M] [limits] [--access-log FILE]
//              [--tokens FILE | --no-auth] [--open-metrics] [--tls-cert FILE --tls-key FILE]
//              [--web-root DIR]
// Flags and their defaults: docs/usage.md.
#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "command.h"
#include "server/server.h"

namespace mocarc::cli {

namespace {

struct ServeArgs {
  std::string db;
  server::ServerOptions options;
  std::size_t head_cache_mb = 64;
  std::size_t frame_cache_mb = 256;
  double header_timeout_s = 10;
  double idle_timeout_s = 30;
  double write_timeout_s = 30;
  double drain_timeout_s = 10;
  std::size_t max_body_mb = 256;
  bool no_access_log = false;
};

std::chrono::milliseconds from_seconds(double s) {
  return std::chrono::milliseconds(static_cast<std::int64_t>(s * 1000.0 + 0.5));
}

// SIGINT and SIGTERM are blocked in every thread and taken by one waiting thread, which stops
// the server: no work happens in a signal handler, and the mask is restored afterwards.
class SignalStop {
 public:
  // Blocked before the server starts any thread, so that every thread inherits the mask.
  SignalStop() {
    sigemptyset(&signals_);
    sigaddset(&signals_, SIGINT);
    sigaddset(&signals_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals_, &previous_);
  }
  void stop_on_signal(server::Server& server) {
    waiter_ = std::thread([this, &server] {
      int signal = 0;
      sigwait(&signals_, &signal);
      if (!done_) server.stop();
    });
  }
  ~SignalStop() {
    done_ = true;
    if (waiter_.joinable()) {
      pthread_kill(waiter_.native_handle(), SIGTERM);  // wakes sigwait if no signal came
      waiter_.join();
    }
    // A signal that arrived while blocked stays pending; drop it rather than die of it.
    timespec none{0, 0};
    while (sigtimedwait(&signals_, nullptr, &none) > 0) {
    }
    pthread_sigmask(SIG_SETMASK, &previous_, nullptr);
  }

 private:
  sigset_t signals_;
  sigset_t previous_;
  std::atomic<bool> done_{false};
  std::thread waiter_;
};

int run_serve(ServeArgs& args, Io& io) {
  args.options.db_path = resolve_db_path(args.db);
  args.options.head_cache_bytes = args.head_cache_mb << 20;
  args.options.tile_cache_bytes = args.frame_cache_mb << 20;
  server::ServerLimits& limits = args.options.limits;
  limits.header_timeout = from_seconds(args.header_timeout_s);
  limits.idle_timeout = from_seconds(args.idle_timeout_s);
  limits.write_timeout = from_seconds(args.write_timeout_s);
  limits.drain_timeout = from_seconds(args.drain_timeout_s);
  limits.max_body_bytes = args.max_body_mb << 20;
  if (args.no_access_log) args.options.access_log.clear();
  std::unique_ptr<server::Server> server;  // outlives the signal waiter, which may stop it
  SignalStop signals;
  {
    auto bound = server::Server::bind(args.options);
    if (!bound) return fail(io, bound.error());
    server = std::move(*bound);
  }
  {
    signals.stop_on_signal(*server);
    io.out << "mocarc: serving " << store::display_name(args.options.db_path) << " on "
           << server->url() << " with " << server->threads() << " I/O threads" << std::endl;
    server->run();
  }
  io.err << "mocarc: server stopped\n";
  return kExitOk;
}

}  // namespace

CommandBody setup_serve(CLI::App& app) {
  auto args = std::make_shared<ServeArgs>();
  CLI::App* sub = app.add_subcommand("serve", "serve decoded clip ranges over HTTP");
  add_db_option(*sub, args->db);
  sub->add_option("--host", args->options.host, "address to listen on")->capture_default_str();
  sub->add_option("--port", args->options.port, "port to listen on (0: any free port)")
      ->capture_default_str()
      ->check(CLI::Range(0, 65535));
  sub->add_option("--threads", args->options.threads,
                  "I/O threads, which hold every connection (0: one per core)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  sub->add_option("--workers", args->options.workers,
                  "threads answering requests: queries, decoding, export (0: one per core)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  sub->add_option("--inline-frames", args->options.inline_frames,
                  "ranges of at most this many frames (with /health, /metrics and the page) are "
                  "answered on the I/O threads, not handed to a worker (0: every request is)")
      ->capture_default_str()
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{1} << 20));
  sub->add_option("--head-cache-mb", args->head_cache_mb,
                  "memory for cached clip headers, skeletons and models, in MiB")
      ->capture_default_str()
      ->check(CLI::Range(0, 1 << 20));
  sub->add_option("--frame-cache-mb", args->frame_cache_mb,
                  "memory for cached decoded blocks, in MiB (0: decode every range)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1 << 20));
  sub->add_option("--web-root", args->options.web_root,
                  "serve the web page under /ui/ from this folder (web/build.mjs's output) "
                  "instead of the embedded one")
      ->check(CLI::ExistingDirectory);
  server::ServerLimits& limits = args->options.limits;
  sub->add_option("--max-header-bytes", limits.max_header_bytes,
                  "request line and headers, together; past it, 431")
      ->capture_default_str()
      ->check(CLI::Range(256, 1 << 24));
  sub->add_option("--header-timeout", args->header_timeout_s,
                  "seconds from a request's first byte to the end of its headers")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 3600.0));
  sub->add_option("--idle-timeout", args->idle_timeout_s,
                  "seconds a keep-alive connection may wait for its next request")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 86400.0));
  sub->add_option("--write-timeout", args->write_timeout_s,
                  "seconds one write to a client may take")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 3600.0));
  sub->add_option("--max-connections", limits.max_connections,
                  "connections open at once; past it, 503")
      ->capture_default_str()
      ->check(CLI::Range(1, 1 << 20));
  sub->add_option("--max-body-mb", args->max_body_mb, "largest upload, in MiB; past it, 413")
      ->capture_default_str()
      ->check(CLI::Range(1, 1 << 16));
  sub->add_option("--max-range-values", limits.max_range_values,
                  "most values (frames x channels) in one range; past it, 413")
      ->capture_default_str()
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 40));
  sub->add_option("--stream-above-values", args->options.stream_above_values,
                  "ranges of more values are sent chunked, as they are written")
      ->capture_default_str()
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{1} << 40));
  sub->add_option("--drain-timeout", args->drain_timeout_s,
                  "seconds SIGTERM waits for requests in flight")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 3600.0));
  args->options.access_log = "-";
  sub->add_option("--access-log", args->options.access_log,
                  "a line per request appended to FILE ('-': standard error)")
      ->capture_default_str();
  sub->add_flag("--no-access-log", args->no_access_log, "write no access log");
  sub->add_option("--tokens", args->options.tokens_path,
                  "access tokens: lines of 'TOKEN read|write NAME'");
  sub->add_flag("--no-auth", args->options.no_auth,
                "serve a non-loopback address without tokens, on purpose");
  sub->add_flag("--open-metrics", args->options.open_metrics, "serve /metrics without a token");
  sub->add_option("--tls-cert", args->options.tls_cert_path,
                  "serve HTTPS with this PEM certificate chain");
  sub->add_option("--tls-key", args->options.tls_key_path, "the certificate's PEM private key");
  return [args](Io& io) { return run_serve(*args, io); };
}

}  // namespace mocarc::cli
