// mocarc serve [--db FILE] [--host 127.0.0.1] [--port 8080] [--threads N] [--head-cache-mb M]
//              [--frame-cache-mb M] [--web-root DIR]
#include <malloc.h>
#include <pthread.h>
#include <signal.h>

#include <atomic>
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
};

// SIGINT and SIGTERM are blocked in every thread and taken by one waiting thread, which stops
// the server: no work happens in a signal handler, and the mask is restored afterwards.
class SignalStop {
 public:
  explicit SignalStop(server::Server& server) {
    sigemptyset(&signals_);
    sigaddset(&signals_, SIGINT);
    sigaddset(&signals_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals_, &previous_);
    waiter_ = std::thread([this, &server] {
      int signal = 0;
      sigwait(&signals_, &signal);
      if (!done_) server.stop();
    });
  }
  ~SignalStop() {
    done_ = true;
    pthread_kill(waiter_.native_handle(), SIGTERM);  // wakes sigwait if no signal came
    waiter_.join();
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

// Requests allocate and free buffers of hundreds of kilobytes (decoded frames, response text).
// By default glibc maps each such buffer afresh and returns freed memory to the system, so that
// every request pays page faults; keeping them in the heap makes memory settle at the peak a
// worker needs and stay there.
void keep_freed_memory() {
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
}

int run_serve(ServeArgs& args, Io& io) {
  keep_freed_memory();
  args.options.db_path = resolve_db_path(args.db);
  args.options.head_cache_bytes = args.head_cache_mb << 20;
  args.options.tile_cache_bytes = args.frame_cache_mb << 20;
  std::unique_ptr<server::Server> server;
  {
    auto bound = server::Server::bind(args.options);
    if (!bound) return fail(io, bound.error());
    server = std::move(*bound);
  }
  {
    // Blocked before run() starts the worker threads, so that they inherit the mask.
    SignalStop stop_on_signal(*server);
    io.out << "mocarc: serving " << args.options.db_path << " on " << server->url() << " with "
           << server->threads() << " worker threads" << std::endl;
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
                  "worker threads, each serving one connection at a time (0: one per core)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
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
  return [args](Io& io) { return run_serve(*args, io); };
}

}  // namespace mocarc::cli
