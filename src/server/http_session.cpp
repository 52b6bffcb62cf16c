#include "server/http_session.h"

#include <algorithm>
#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <optional>
#include <streambuf>

#include "server/compression.h"
#include "server/request_params.h"

namespace mocarc::server {

namespace {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = net::ip::tcp;
using Clock = std::chrono::steady_clock;
using Request = http::request<http::string_body>;
using Response = http::response<http::string_body>;

// Bodies of requests that carry none worth reading (a GET with a body) are read up to this and
// dropped.
constexpr std::size_t kIgnoredBodyBytes = 64 * 1024;
// How long a TLS connection closing after its answer waits for the client's close_notify.
constexpr std::chrono::milliseconds kCloseNotifyWait{1000};
// A streamed answer is written in pieces of this size, at most kStreamChunksAhead of them
// waiting for the client: what a slow reader costs the server in memory.
constexpr std::size_t kStreamChunkBytes = 64 * 1024;
constexpr std::size_t kStreamChunksAhead = 8;

std::string_view view(beast::string_view s) { return {s.data(), s.size()}; }
beast::string_view view(std::string_view s) { return {s.data(), s.size()}; }

std::string client_address(const tcp::socket& socket) {
  beast::error_code ec;
  const tcp::endpoint peer = socket.remote_endpoint(ec);
  if (ec) return "-";
  const auto address = peer.address();
  const std::string host = address.is_v6() ? "[" + address.to_string() + "]" : address.to_string();
  return host + ":" + std::to_string(peer.port());
}

// Which token a request needs: none for /health and the page (a browser opening a page can't
// send a header; the page asks for a token before it reads the API), read (or none, with
// --open-metrics) for /metrics, write to change the archive, read for everything else.
std::optional<Scope> needed_scope(http::verb method, std::string_view target, bool open_metrics) {
  const std::string_view path = target.substr(0, target.find('?'));
  if (path == "/health") return std::nullopt;
  const bool read = method == http::verb::get || method == http::verb::head;
  if (read && (path == "/" || path == "/ui" || path.starts_with("/ui/"))) return std::nullopt;
  if (path == "/metrics" && open_metrics) return std::nullopt;
  if (method == http::verb::put || method == http::verb::delete_) return Scope::kWrite;
  return Scope::kRead;
}

// The pieces of a streamed answer between the worker that writes them and the connection that
// sends them. The writer waits when kStreamChunksAhead pieces are queued; the connection is
// woken when a piece arrives and it has nothing to send.
class ChunkPipe {
 public:
  enum class State { kChunk, kWait, kDone, kFailed };

  ChunkPipe(std::chrono::milliseconds write_timeout, const std::atomic<bool>& abandoned)
      : give_up_after_(write_timeout), abandoned_(abandoned) {}

  void set_wake(std::function<void()> wake) {
    const std::lock_guard lock(mutex_);
    wake_ = std::move(wake);
  }

  // Worker side: false once the connection is gone (or has stopped taking pieces for longer
  // than a write may last).
  bool push(std::string chunk) {
    std::function<void()> wake;
    {
      std::unique_lock lock(mutex_);
      // Woken by the connection; checked every so often for a drain whose time is up.
      const auto deadline = Clock::now() + give_up_after_ + std::chrono::seconds(1);
      while (!closed_ && chunks_.size() >= kStreamChunksAhead) {
        if (abandoned_ || Clock::now() > deadline) closed_ = true;
        room_.wait_for(lock, std::chrono::milliseconds(100));
      }
      if (closed_) return false;
      chunks_.push_back(std::move(chunk));
      if (waiting_) {
        waiting_ = false;
        wake = wake_;
      }
    }
    if (wake) wake();
    return true;
  }
  void finish(bool ok) {
    std::function<void()> wake;
    {
      const std::lock_guard lock(mutex_);
      finished_ = true;
      failed_ = !ok;
      if (waiting_) {
        waiting_ = false;
        wake = wake_;
      }
    }
    if (wake) wake();
  }

  // Connection side.
  State take(std::string& chunk) {
    const std::lock_guard lock(mutex_);
    if (!chunks_.empty()) {
      chunk = std::move(chunks_.front());
      chunks_.pop_front();
      room_.notify_one();
      return State::kChunk;
    }
    if (finished_) return failed_ ? State::kFailed : State::kDone;
    waiting_ = true;
    return State::kWait;
  }
  void close() {
    {
      const std::lock_guard lock(mutex_);
      closed_ = true;
      wake_ = nullptr;
      chunks_.clear();
    }
    room_.notify_all();
  }

 private:
  const std::chrono::milliseconds give_up_after_;
  const std::atomic<bool>& abandoned_;
  std::mutex mutex_;
  std::condition_variable room_;
  std::deque<std::string> chunks_;
  std::function<void()> wake_;
  bool waiting_ = false, finished_ = false, failed_ = false, closed_ = false;
};

// An ostream's buffer that cuts what is written into pieces for the pipe, coding them on the
// way when the client asked for gzip or br.
class PipeWriter : public std::streambuf {
 public:
  PipeWriter(ChunkPipe& pipe, ContentCoding coding)
      : pipe_(pipe), coder_(Compressor::make(coding)), buffer_(kStreamChunkBytes) {
    setp(buffer_.data(), buffer_.data() + buffer_.size());
  }
  // The end of the body: what is left, and the coder's tail.
  bool finish() {
    if (!flush_buffer()) return false;
    if (coder_) {
      std::string tail;
      coder_->finish(tail);
      if (!tail.empty() && !pipe_.push(std::move(tail))) failed_ = true;
    }
    return !failed_;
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
  int sync() override { return 0; }  // pieces go out whole, when full

 private:
  bool flush_buffer() {
    const std::size_t n = static_cast<std::size_t>(pptr() - pbase());
    if (n > 0 && !failed_) {
      std::string piece;
      if (coder_) {
        coder_->append(std::string_view(pbase(), n), piece);
      } else {
        piece.assign(pbase(), n);
      }
      if (!piece.empty() && !pipe_.push(std::move(piece))) failed_ = true;
    }
    setp(buffer_.data(), buffer_.data() + buffer_.size());
    return !failed_;
  }

  ChunkPipe& pipe_;
  std::unique_ptr<Compressor> coder_;
  std::vector<char> buffer_;
  bool failed_ = false;
};

// What a request's answer needs once the parser has moved on.
struct Exchange {
  Clock::time_point start;
  std::string id;
  std::string method;
  std::string target;
  unsigned version = 11;
  bool keep_alive = true;
  bool head = false;
  std::uint64_t body_bytes = 0;
  Endpoint endpoint = Endpoint::kOther;
  int status = 0;
};

// What a worker needs to answer a request.
struct Work {
  std::string target;
  std::string method;
  std::string if_none_match;
  std::string accept_encoding;
  std::string content_type;
  std::string body;
  QueryParams params;
  bool head = false;
};

template <class Stream>
class Session : public SessionBase, public std::enable_shared_from_this<Session<Stream>> {
 public:
  template <class... Args>
  Session(std::shared_ptr<SessionShared> shared, std::string client, Args&&... stream_args)
      : shared_(std::move(shared)),
        limits_(shared_->options.limits),
        client_(std::move(client)),
        stream_(std::forward<Args>(stream_args)...) {
    shared_->connections.fetch_add(1);
  }

  ~Session() override {
    {
      const std::lock_guard lock(shared_->sessions_mutex);
      shared_->sessions.erase(key_);
    }
    if (shared_->connections.fetch_sub(1) == 1 && shared_->draining) {
      shared_->on_drained();
    }
  }

  void start() {
    {
      const std::lock_guard lock(shared_->sessions_mutex);
      key_ = shared_->next_session++;
      shared_->sessions.emplace(key_, this->weak_from_this());
    }
    if constexpr (kTls) {
      lowest().expires_after(limits_.header_timeout);
      stream_.async_handshake(net::ssl::stream_base::server,
                              [self = this->shared_from_this()](beast::error_code ec) {
                                if (ec) return self->close();
                                self->wait_for_request();
                              });
    } else {
      net::dispatch(stream_.get_executor(),
                    [self = this->shared_from_this()] { self->wait_for_request(); });
    }
  }

  void drain() override {
    net::post(stream_.get_executor(), [self = this->shared_from_this()] {
      if (self->idle_) self->close();
    });
  }

 private:
  static constexpr bool kTls = !std::is_same_v<Stream, beast::tcp_stream>;

  beast::tcp_stream& lowest() { return beast::get_lowest_layer(stream_); }

  // Between requests: no timer but the idle one runs until the next request's first byte.
  void wait_for_request() {
    if (shared_->draining) return close();
    if (buffer_.size() > 0) return read_header();  // a pipelined request is here already
    idle_ = true;
    lowest().expires_after(limits_.idle_timeout);
    stream_.async_read_some(buffer_.prepare(4096),
                            [self = this->shared_from_this()](beast::error_code ec, std::size_t n) {
                              self->idle_ = false;
                              if (ec) return self->close();
                              self->buffer_.commit(n);
                              self->read_header();
                            });
  }

  void read_header() {
    parser_.emplace();
    parser_->header_limit(static_cast<std::uint32_t>(limits_.max_header_bytes));
    // Checked against a Content-Length as soon as the headers are in: the largest body any
    // request may have; on_header narrows it.
    body_cap_ = std::max(limits_.max_body_bytes, kIgnoredBodyBytes);
    parser_->body_limit(body_cap_);
    lowest().expires_after(limits_.header_timeout);
    http::async_read_header(stream_, buffer_, *parser_,
                            [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
                              self->on_header(ec);
                            });
  }

  void on_header(beast::error_code ec) {
    exchange_ = Exchange{};
    exchange_.start = Clock::now();
    exchange_.id = shared_->ids.next();
    exchange_.keep_alive = false;  // until the request is known to be well formed
    if (ec == http::error::end_of_stream || ec == beast::error::timeout ||
        ec == net::error::operation_aborted || ec == net::error::connection_reset ||
        ec == net::error::eof) {
      return close();  // gone, or too slow to send its headers: nobody to answer
    }
    if (ec == http::error::body_limit) {
      return refuse(
          413, "the body is larger than " + std::to_string(body_cap_) + " bytes (--max-body-mb)");
    }
    if (ec == http::error::header_limit) {
      return refuse(431, "the request line and headers are longer than " +
                             std::to_string(limits_.max_header_bytes) +
                             " bytes (--max-header-bytes)");
    }
    if (ec) return refuse(400, "malformed request: " + ec.message());

    const auto& req = parser_->get();
    exchange_.method = std::string(req.method_string());
    exchange_.target = std::string(req.target());
    exchange_.version = req.version();
    exchange_.keep_alive = req.keep_alive();
    exchange_.head = req.method() == http::verb::head;
    const bool has_body = !parser_->is_done();

    const http::verb method = req.method();
    if (method != http::verb::get && method != http::verb::head && method != http::verb::put &&
        method != http::verb::delete_) {
      if (has_body) exchange_.keep_alive = false;  // its body is not read
      Response res = error_answer(405, exchange_.method +
                                           " is not served (the API takes GET, "
                                           "HEAD, PUT and DELETE)");
      res.set(http::field::allow, "GET, HEAD, PUT, DELETE");
      return send(std::move(res), Endpoint::kOther);
    }
    if (shared_->tokens) {
      if (const auto needed =
              needed_scope(method, view(req.target()), shared_->options.open_metrics)) {
        const auto found = shared_->tokens->check(view(req[http::field::authorization]));
        if (!found || !allows(found->scope, *needed)) {
          if (has_body) exchange_.keep_alive = false;
          Response res =
              !found ? error_answer(401, req[http::field::authorization].empty()
                                             ? "this server needs a token: send "
                                               "'Authorization: Bearer TOKEN'"
                                             : "the token is not known to this server")
                     : error_answer(403, "the token of " + found->name + " may read but not write");
          if (!found) res.set(http::field::www_authenticate, "Bearer");
          return send(std::move(res), Endpoint::kOther);
        }
      }
    }
    if (method == http::verb::put) {
      const auto length = parser_->content_length();
      if (!length && !parser_->chunked()) {
        return refuse(411, "an upload needs a Content-Length (or a chunked body)");
      }
      if (length && *length > limits_.max_body_bytes) {
        return refuse(413, "the body of " + std::to_string(*length) + " bytes is larger than " +
                               std::to_string(limits_.max_body_bytes) + " bytes (--max-body-mb)");
      }
      body_cap_ = limits_.max_body_bytes;
      parser_->body_limit(body_cap_);
    }
    if (method != http::verb::put) {
      body_cap_ = kIgnoredBodyBytes;
      if (parser_->content_length().value_or(0) > body_cap_) {
        return refuse(413, "a " + exchange_.method + " request's body may hold " +
                               std::to_string(body_cap_) + " bytes at most");
      }
      parser_->body_limit(body_cap_);
    }
    if (!has_body) return dispatch();
    if (beast::iequals(req[http::field::expect], "100-continue")) {
      auto cont = std::make_shared<http::response<http::empty_body>>(http::status::continue_,
                                                                     req.version());
      lowest().expires_after(limits_.write_timeout);
      http::async_write(stream_, *cont,
                        [self = this->shared_from_this(), cont](beast::error_code ec, std::size_t) {
                          if (ec) return self->close();
                          self->read_body();
                        });
      return;
    }
    read_body();
  }

  void read_body() {
    // Time to send the body at a modest 1 MB/s, on top of the header timeout.
    const auto length = parser_->content_length().value_or(limits_.max_body_bytes);
    lowest().expires_after(limits_.header_timeout + std::chrono::milliseconds(length / 1000));
    http::async_read(stream_, buffer_, *parser_,
                     [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
                       if (ec == http::error::body_limit) {
                         return self->refuse(413, "the body is larger than " +
                                                      std::to_string(self->body_cap_) + " bytes");
                       }
                       if (ec) return self->close();
                       self->dispatch();
                     });
  }

  void dispatch() {
    lowest().expires_never();
    auto work = std::make_shared<Work>();
    Request& req = parser_->get();
    work->target = exchange_.target;
    work->method = exchange_.head ? "GET" : exchange_.method;
    work->head = exchange_.head;
    work->if_none_match = std::string(req[http::field::if_none_match]);
    work->accept_encoding = std::string(req[http::field::accept_encoding]);
    work->content_type = std::string(req[http::field::content_type]);
    work->body = std::move(req.body());
    const bool writes = req.method() == http::verb::put || req.method() == http::verb::delete_;
    parser_.reset();
    work->params = parse_query(work->target);
    if (!writes && answered_inline(request_of(*work), shared_->options.inline_frames)) {
      return respond(answer(*work), *work);
    }
    WorkerPool& pool = writes ? shared_->writes : shared_->requests;
    pool.post([self = this->shared_from_this(), work] {
      ApiResponse answered = self->answer(*work);
      net::post(self->stream_.get_executor(),
                [self, work, answered = std::move(answered)]() mutable {
                  self->respond(std::move(answered), *work);
                });
    });
  }

  static ApiRequest request_of(const Work& work) {
    return ApiRequest{work.target, work.params,       work.if_none_match, work.method,
                      work.body,   work.content_type, work.head};
  }

  ApiResponse answer(const Work& work) {
    try {
      return shared_->api.handle(request_of(work));
    } catch (const std::exception& e) {
      return error_response(500, std::string("internal error: ") + e.what());
    }
  }

  Response error_answer(int status, const std::string& message) {
    ApiResponse answer = error_response(status, message);
    Response res{static_cast<http::status>(status), exchange_.version};
    res.set(http::field::content_type, answer.content_type);
    res.body() = std::move(answer.body);
    return res;
  }

  // An answer after which the connection closes (the rest of the request is not read).
  void refuse(int status, const std::string& message) {
    exchange_.keep_alive = false;
    parser_.reset();
    send(error_answer(status, message), Endpoint::kOther);
  }

  void respond(ApiResponse answer, const Work& work) {
    const ContentCoding coding = answer.compressible
                                     ? choose_coding(work.accept_encoding, answer.content_type)
                                     : ContentCoding::kIdentity;
    if (answer.stream) return respond_streamed(std::move(answer), coding);
    Response res{static_cast<http::status>(answer.status), exchange_.version};
    for (auto& [name, value] : answer.headers) res.set(name, value);
    if (!answer.content_type.empty()) {
      res.set(http::field::content_type, answer.content_type);
      if (coding != ContentCoding::kIdentity && !answer.body.empty()) {
        answer.body = compress(answer.body, coding);
        res.set(http::field::content_encoding, view(coding_name(coding)));
      }
      res.body() = std::move(answer.body);
    }
    send(std::move(res), answer.endpoint);
  }

  void send(Response res, Endpoint endpoint) {
    exchange_.endpoint = endpoint;
    exchange_.status = static_cast<int>(res.result_int());
    res.set("X-Request-Id", exchange_.id);
    if (shared_->draining) exchange_.keep_alive = false;
    res.keep_alive(exchange_.keep_alive);
    const bool bodiless =
        res.result_int() == 304 || res.result_int() == 204 || res.result_int() < 200;
    if (!bodiless) res.content_length(res.body().size());
    if (exchange_.head) {
      res.body().clear();  // the length stays that of the body a GET would get
    } else {
      exchange_.body_bytes = res.body().size();
    }
    auto message = std::make_shared<Response>(std::move(res));
    lowest().expires_after(limits_.write_timeout);
    http::async_write(stream_, *message,
                      [self = this->shared_from_this(), message](
                          beast::error_code ec, std::size_t) { self->finished(!ec); });
  }

  void respond_streamed(ApiResponse answer, ContentCoding coding) {
    http::response<http::empty_body> res{static_cast<http::status>(answer.status),
                                         exchange_.version};
    for (auto& [name, value] : answer.headers) res.set(name, value);
    res.set(http::field::content_type, answer.content_type);
    if (coding != ContentCoding::kIdentity) {
      res.set(http::field::content_encoding, view(coding_name(coding)));
    }
    res.set("X-Request-Id", exchange_.id);
    if (shared_->draining) exchange_.keep_alive = false;
    res.keep_alive(exchange_.keep_alive);
    res.chunked(true);
    exchange_.endpoint = answer.endpoint;
    exchange_.status = answer.status;

    auto header = std::make_shared<http::response<http::empty_body>>(std::move(res));
    auto serializer = std::make_shared<http::response_serializer<http::empty_body>>(*header);
    lowest().expires_after(limits_.write_timeout);
    if (exchange_.head) {
      // GET's headers (chunked: the length is known only once the body is written), no body.
      http::async_write_header(stream_, *serializer,
                               [self = this->shared_from_this(), header, serializer](
                                   beast::error_code ec, std::size_t) { self->finished(!ec); });
      return;
    }

    pipe_ = std::make_shared<ChunkPipe>(limits_.write_timeout, shared_->abandoned);
    // The wake keeps the connection alive while it waits for the next piece (no read or write of
    // its own is pending then); close() and the pipe's end let it go.
    pipe_->set_wake([self = this->shared_from_this()] {
      net::post(self->stream_.get_executor(), [self] { self->pump(); });
    });
    shared_->streams.post([pipe = pipe_, stream = std::move(answer.stream), coding] {
      PipeWriter writer(*pipe, coding);
      bool ok = false;
      try {
        std::ostream out(&writer);
        stream(out);
        ok = out.good() && writer.finish();
      } catch (const std::exception&) {
      }
      pipe->finish(ok);
    });

    http::async_write_header(
        stream_, *serializer,
        [self = this->shared_from_this(), header, serializer](beast::error_code ec, std::size_t) {
          if (ec) return self->stream_failed();
          self->pump();
        });
  }

  // Sends the next piece of a streamed answer, if one is ready.
  void pump() {
    if (!pipe_ || writing_) return;
    switch (pipe_->take(chunk_)) {
      case ChunkPipe::State::kWait:
        return;
      case ChunkPipe::State::kFailed:
        return stream_failed();
      case ChunkPipe::State::kChunk:
        writing_ = true;
        exchange_.body_bytes += chunk_.size();
        lowest().expires_after(limits_.write_timeout);
        net::async_write(stream_, http::make_chunk(net::buffer(chunk_)),
                         [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
                           self->writing_ = false;
                           if (ec) return self->stream_failed();
                           self->pump();
                         });
        return;
      case ChunkPipe::State::kDone:
        writing_ = true;
        lowest().expires_after(limits_.write_timeout);
        net::async_write(stream_, http::make_chunk_last(),
                         [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
                           self->writing_ = false;
                           self->pipe_.reset();
                           self->finished(!ec);
                         });
        return;
    }
  }

  // The client is gone, or the export failed midway: the answer cannot be finished, so the
  // connection is closed without its last chunk (the client sees it cut short).
  void stream_failed() {
    if (pipe_) pipe_->close();
    pipe_.reset();
    exchange_.keep_alive = false;
    finished(false);
  }

  void finished(bool written) {
    const double seconds = std::chrono::duration<double>(Clock::now() - exchange_.start).count();
    shared_->metrics.record_request(exchange_.endpoint, exchange_.status, seconds,
                                    exchange_.body_bytes);
    if (shared_->log.enabled()) {
      shared_->log.write({client_, exchange_.method, exchange_.target, exchange_.status,
                          exchange_.body_bytes, static_cast<std::int64_t>(seconds * 1e6),
                          exchange_.id});
    }
    if (!written) return close();
    if (!exchange_.keep_alive) return close_after_answer();
    wait_for_request();
  }

  // The end of a connection after a whole answer, when nothing else is under way on it: over
  // TLS, with close_notify first, so that the client can tell the end from a cut connection.
  // The client's close_notify is waited for a moment only (it may be gone).
  void close_after_answer() {
    if constexpr (kTls) {
      lowest().expires_after(
          std::min<std::chrono::milliseconds>(limits_.write_timeout, kCloseNotifyWait));
      stream_.async_shutdown(
          [self = this->shared_from_this()](beast::error_code) { self->close(); });
    } else {
      close();
    }
  }

  void close() {
    if (pipe_) pipe_->close();
    pipe_.reset();
    beast::error_code ec;
    if constexpr (kTls) {
      // Without close_notify (close_after_answer sends it): the connection failed, timed out or
      // is cut short, and an exchange would wait on a client that may be gone.
      lowest().socket().shutdown(tcp::socket::shutdown_both, ec);
      lowest().close();
    } else {
      stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
      stream_.close();
    }
  }

  std::shared_ptr<SessionShared> shared_;
  const ServerLimits& limits_;
  std::string client_;
  Stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  Exchange exchange_;
  std::shared_ptr<ChunkPipe> pipe_;
  std::string chunk_;
  bool writing_ = false;
  std::size_t body_cap_ = kIgnoredBodyBytes;
  std::atomic<bool> idle_{false};
  std::uint64_t key_ = 0;
};

}  // namespace

void SessionShared::drain_all() {
  std::vector<std::shared_ptr<SessionBase>> live;
  {
    const std::lock_guard lock(sessions_mutex);
    for (auto& [key, weak] : sessions) {
      if (auto session = weak.lock()) live.push_back(std::move(session));
    }
  }
  for (auto& session : live) session->drain();
}

void start_session(std::shared_ptr<SessionShared> shared, tcp::socket socket,
                   net::ssl::context* tls) {
  beast::error_code ec;
  socket.set_option(tcp::no_delay(true), ec);
  std::string client = client_address(socket);
  if (tls) {
    std::make_shared<Session<beast::ssl_stream<beast::tcp_stream>>>(
        std::move(shared), std::move(client), std::move(socket), *tls)
        ->start();
  } else {
    std::make_shared<Session<beast::tcp_stream>>(std::move(shared), std::move(client),
                                                 std::move(socket))
        ->start();
  }
}

}  // namespace mocarc::server
