// refuse_connection (http_session.h): the answer to a connection past --max-connections, apart
// from the sessions it never becomes.
#include <algorithm>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/ssl.hpp>
#include <chrono>
#include <string>
#include <type_traits>

#include "server/http_session.h"

namespace mocarc::server {

namespace net = boost::asio;
namespace beast = boost::beast;
using tcp = net::ip::tcp;

namespace {

// A refusal's handshake (TLS), 503 and lingering read together may take this long (or the
// header timeout, if shorter): a flood of slow clients past the limit holds little.
constexpr std::chrono::milliseconds kRefusalTimeout{2000};
// Past this many refusals under way, a connection is closed at once: each costs a socket (and
// for TLS an SSL object) until it ends.
constexpr std::size_t kMaxRefusals = 64;

const std::string& busy_answer() {
  static const std::string text = [] {
    const std::string body =
        error_response(503, "the server has as many connections as it takes (--max-connections)")
            .body;
    return "HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/json\r\n"
           "Connection: close\r\nRetry-After: 1\r\nContent-Length: " +
           std::to_string(body.size()) + "\r\n\r\n" + body;
  }();
  return text;
}

// One refused connection, plain (Stream = beast::tcp_stream) or TLS (an ssl_stream over one):
// the 503, our side closed, then what the client sent (its request) read and dropped until it
// closes or the deadline passes, so that closing does not reset the connection and lose the 503.
// Over TLS our side is closed with close_notify, and the TLS shutdown reads (and drops) what
// the client sent until its own close_notify or its close.
template <typename Stream>
struct Refusal {
  static constexpr bool kTls = !std::is_same_v<Stream, beast::tcp_stream>;

  template <typename... StreamArgs>
  explicit Refusal(std::shared_ptr<SessionShared> shared_in, StreamArgs&&... stream_args)
      : shared(std::move(shared_in)), stream(std::forward<StreamArgs>(stream_args)...) {}
  ~Refusal() { shared->refusals.fetch_sub(1); }

  static void answer(const std::shared_ptr<Refusal>& self) {
    net::async_write(self->stream, net::buffer(busy_answer()),
                     [self](beast::error_code ec, std::size_t) {
                       if (ec) return self->close();
                       if constexpr (kTls) {
                         self->stream.async_shutdown([self](beast::error_code) { self->close(); });
                       } else {
                         beast::error_code shut;
                         self->stream.socket().shutdown(tcp::socket::shutdown_send, shut);
                         linger(self);
                       }
                     });
  }
  static void linger(const std::shared_ptr<Refusal>& self) {
    beast::get_lowest_layer(self->stream)
        .async_read_some(net::buffer(self->scratch), [self](beast::error_code ec, std::size_t) {
          if (ec) return self->close();
          linger(self);
        });
  }
  void close() {
    beast::error_code ec;
    beast::get_lowest_layer(stream).socket().shutdown(tcp::socket::shutdown_both, ec);
    beast::get_lowest_layer(stream).close();
  }

  std::shared_ptr<SessionShared> shared;
  Stream stream;
  char scratch[4096];
};

}  // namespace

void refuse_connection(const std::shared_ptr<SessionShared>& shared, tcp::socket socket,
                       net::ssl::context* tls) {
  if (shared->refusals.fetch_add(1) >= kMaxRefusals) {
    shared->refusals.fetch_sub(1);
    beast::error_code ec;
    socket.close(ec);
    return;
  }
  const auto deadline =
      std::min<std::chrono::milliseconds>(shared->options.limits.header_timeout, kRefusalTimeout);
  if (tls) {
    using TlsRefusal = Refusal<beast::ssl_stream<beast::tcp_stream>>;
    auto refusal = std::make_shared<TlsRefusal>(shared, std::move(socket), *tls);
    // One deadline for all of it: tcp_stream's expiry holds until it is set again.
    beast::get_lowest_layer(refusal->stream).expires_after(deadline);
    refusal->stream.async_handshake(net::ssl::stream_base::server, [refusal](beast::error_code ec) {
      if (ec) return refusal->close();
      TlsRefusal::answer(refusal);
    });
    return;
  }
  using PlainRefusal = Refusal<beast::tcp_stream>;
  auto refusal = std::make_shared<PlainRefusal>(shared, std::move(socket));
  refusal->stream.expires_after(deadline);
  PlainRefusal::answer(refusal);
}

}  // namespace mocarc::server
