#include "server/server.h"

#include <atomic>
#include <chrono>
#include <nlohmann/json.hpp>
#include <thread>

#include "server/api.h"
#include "server/archive_pool.h"
#include "server/clip_cache.h"

// After Eigen (through the headers above): httplib.h brings <resolv.h>, whose `_res` macro
// clashes with a parameter name in Eigen.
#include <httplib.h>

namespace mocarc::server {

namespace {

using Clock = std::chrono::steady_clock;

// An idle keep-alive connection holds its worker this long before the worker serves another.
constexpr time_t kKeepAliveTimeoutS = 2;
// Requests on one connection before the server closes it, so that connections waiting for a
// worker get their turn.
constexpr std::size_t kKeepAliveMaxRequests = 100;
// GET requests carry no body.
constexpr std::size_t kMaxRequestBodyBytes = 64 * 1024;
constexpr std::size_t kStreamBufferBytes = 64 * 1024;

// What the logger needs of the request this worker thread is serving (a worker serves one
// request at a time, from routing to the last byte written).
struct RequestState {
  bool routed = false;
  Clock::time_point start;
  Endpoint endpoint = Endpoint::kOther;
  std::uint64_t streamed_bytes = 0;
};
thread_local RequestState t_request;

std::string json_error(const std::string& message) {
  return nlohmann::json{{"error", message}}.dump(-1, ' ', false,
                                                 nlohmann::json::error_handler_t::replace) +
         '\n';
}

std::string library_refusal(int status) {
  const char* what = "the request was refused";
  switch (status) {
    case 400:
      what = "malformed request";
      break;
    case 404:
      what = "no such path";
      break;
    case 413:
      what = "request body too large (the API takes GET requests)";
      break;
    case 414:
      what = "request target too long";
      break;
  }
  return std::string(what) + " (HTTP " + std::to_string(status) + ")";
}

// Collects a streamed body into pieces of kStreamBufferBytes for the chunked encoder. Once the
// client is gone, writes fail, so that the export stops producing text nobody reads.
class SinkBuffer : public std::streambuf {
 public:
  explicit SinkBuffer(httplib::DataSink& sink) : sink_(sink), buffer_(kStreamBufferBytes) {
    setp(buffer_.data(), buffer_.data() + buffer_.size());
  }

 protected:
  int_type overflow(int_type ch) override {
    if (!flush_buffer()) return traits_type::eof();
    if (!traits_type::eq_int_type(ch, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(ch);
      pbump(1);
    }
    return traits_type::not_eof(ch);
  }
  int sync() override { return flush_buffer() ? 0 : -1; }

 private:
  bool flush_buffer() {
    const std::size_t n = static_cast<std::size_t>(pptr() - pbase());
    if (n > 0) {
      if (failed_ || !sink_.write(pbase(), n)) failed_ = true;
      if (!failed_) t_request.streamed_bytes += n;
      setp(buffer_.data(), buffer_.data() + buffer_.size());
    }
    return !failed_;
  }

  httplib::DataSink& sink_;
  std::vector<char> buffer_;
  bool failed_ = false;
};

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
  return Status::success();
}

struct Server::Impl {
  Impl(ServerOptions options_in, std::unique_ptr<ArchivePool> pool)
      : options(std::move(options_in)),
        archives(std::move(pool)),
        heads(options.head_cache_bytes),
        tiles(options.tile_cache_bytes),
        api(*archives, heads, tiles, metrics, options.stream_above_values) {
    if (!options.web_root.empty()) api.serve_web_from(options.web_root);
  }

  void install_routes();

  ServerOptions options;
  std::unique_ptr<ArchivePool> archives;
  ClipCache heads;
  TileCache tiles;
  ServerMetrics metrics;
  Api api;
  httplib::Server http;
  int port = 0;
  int threads = 0;
  std::atomic<bool> stop_requested{false};
  std::atomic<bool> run_entered{false};
  std::atomic<bool> run_done{false};
};

void Server::Impl::install_routes() {
  http.new_task_queue = [n = threads] { return new httplib::ThreadPool(n); };
  http.set_tcp_nodelay(true);
  // httplib's default sets SO_REUSEPORT, which lets a second server bind the same port and take
  // half its connections; SO_REUSEADDR alone allows a quick restart and refuses a port in use.
  http.set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  });
  http.set_keep_alive_timeout(kKeepAliveTimeoutS);
  http.set_keep_alive_max_count(kKeepAliveMaxRequests);
  http.set_payload_max_length(kMaxRequestBodyBytes);

  http.set_pre_routing_handler([](const httplib::Request&, httplib::Response&) {
    t_request = RequestState{true, Clock::now(), Endpoint::kOther, 0};
    return httplib::Server::HandlerResponse::Unhandled;
  });
  http.Get(".*", [this](const httplib::Request& req, httplib::Response& res) {
    const std::string if_none_match = req.get_header_value("If-None-Match");
    ApiResponse answer = api.handle(ApiRequest{req.target, req.params, if_none_match});
    t_request.endpoint = answer.endpoint;
    res.status = answer.status;
    for (auto& [name, value] : answer.headers) res.set_header(name, value);
    if (answer.stream) {
      res.set_chunked_content_provider(
          answer.content_type,
          [stream = std::move(answer.stream)](std::size_t, httplib::DataSink& sink) {
            SinkBuffer buffer(sink);
            std::ostream out(&buffer);
            stream(out);
            out.flush();
            if (!out) return false;  // the client went away
            sink.done();
            return true;
          });
    } else if (!answer.compressible && !answer.content_type.empty()) {
      // httplib compresses bodies and chunked streams, not a provider of known length.
      auto body = std::make_shared<const std::string>(std::move(answer.body));
      res.set_content_provider(
          body->size(), answer.content_type,
          [body](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
            return sink.write(body->data() + offset, length);
          });
    } else if (!answer.content_type.empty()) {
      res.body = std::move(answer.body);
      res.set_header("Content-Type", answer.content_type);
    }
  });
  const auto not_allowed = [](const httplib::Request& req, httplib::Response& res) {
    res.status = 405;
    res.set_header("Allow", "GET, HEAD");
    res.set_content(json_error(req.method + " is not served: the API is read-only (GET, HEAD)"),
                    "application/json");
  };
  http.Post(".*", not_allowed);
  http.Put(".*", not_allowed);
  http.Patch(".*", not_allowed);
  http.Delete(".*", not_allowed);
  // Errors the library answers itself (a malformed request line, a header too long ...) get a
  // JSON body like the API's own.
  http.set_error_handler(
      httplib::Server::HandlerWithResponse([](const httplib::Request&, httplib::Response& res) {
        if (!res.body.empty() || res.is_chunked_content_provider_) {
          return httplib::Server::HandlerResponse::Unhandled;
        }
        res.set_content(json_error(library_refusal(res.status)), "application/json");
        return httplib::Server::HandlerResponse::Handled;
      }));
  http.set_exception_handler(
      [](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
        std::string what = "unknown exception";
        try {
          if (ep) std::rethrow_exception(ep);
        } catch (const std::exception& e) {
          what = e.what();
        } catch (...) {
        }
        res.status = 500;
        res.set_content(json_error("internal error: " + what), "application/json");
      });
  http.set_logger([this](const httplib::Request&, const httplib::Response& res) {
    const double seconds =
        t_request.routed ? std::chrono::duration<double>(Clock::now() - t_request.start).count()
                         : 0.0;
    metrics.record_request(t_request.routed ? t_request.endpoint : Endpoint::kOther, res.status,
                           seconds, res.body.size() + t_request.streamed_bytes);
    t_request = RequestState{};
  });
}

Server::Server(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Server::~Server() { stop(); }

Result<std::unique_ptr<Server>> Server::bind(const ServerOptions& options) {
  MOCARC_RETURN_IF_ERROR(options.validate());
  auto pool = ArchivePool::open(options.db_path);
  if (!pool) return pool.error();
  auto impl = std::make_unique<Impl>(options, std::move(*pool));
  impl->threads = options.threads > 0
                      ? options.threads
                      : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  impl->install_routes();
  const std::string where = options.host + ":" + std::to_string(options.port);
  if (options.port == 0) {
    impl->port = impl->http.bind_to_any_port(options.host);
    if (impl->port <= 0) {
      return make_error(ErrorCode::kIo, "serve: cannot listen on " + options.host +
                                            " (not an address of this machine?)");
    }
  } else {
    if (!impl->http.bind_to_port(options.host, options.port)) {
      return make_error(ErrorCode::kIo, "serve: cannot listen on " + where +
                                            " (port in use, or not an address of this machine?)");
    }
    impl->port = options.port;
  }
  return std::unique_ptr<Server>(new Server(std::move(impl)));
}

const std::string& Server::host() const { return impl_->options.host; }
int Server::port() const { return impl_->port; }
int Server::threads() const { return impl_->threads; }

std::string Server::url() const {
  const std::string& host = impl_->options.host;
  const bool ipv6 = host.find(':') != std::string::npos;
  return "http://" + (ipv6 ? "[" + host + "]" : host) + ":" + std::to_string(impl_->port);
}

void Server::run() {
  impl_->run_entered = true;
  if (!impl_->stop_requested) impl_->http.listen_after_bind();
  impl_->run_done = true;
}

void Server::stop() {
  impl_->stop_requested = true;
  if (!impl_->run_entered || impl_->run_done) return;
  // run() has begun: wait for the listener to be up, since httplib's stop() does nothing
  // before it is.
  while (!impl_->http.is_running() && !impl_->run_done) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  impl_->http.stop();
}

const ServerMetrics& Server::metrics() const { return impl_->metrics; }

}  // namespace mocarc::server
