// refuse_connection (http_session.h): the answer to a connection past --max-connections, apart
// from the sessions it never becomes.
#include <algorithm>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/ssl.hpp>
#include <chrono>
#include <string>

#include "server/http_session.h"

namespace mocarc::server {

namespace net = boost::asio;
namespace beast = boost::beast;
using tcp = net::ip::tcp;

namespace {

// A TLS refusal's handshake, 503 and lingering read together may take this long (or the header
// timeout, if shorter): a flood of slow handshakes past the limit holds little.
constexpr std::chrono::milliseconds kTlsRefusalTimeout{2000};
// Past this many TLS refusals under way, a connection is closed at once: each costs a socket
// and an SSL object until it ends.
constexpr std::size_t kMaxTlsRefusals = 64;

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

struct TlsRefusal {
  TlsRefusal(std::shared_ptr<SessionShared> shared_in, tcp::socket socket, net::ssl::context& tls)
      : shared(std::move(shared_in)), stream(std::move(socket), tls) {}
  ~TlsRefusal() { shared->tls_refusals.fetch_sub(1); }

  // After the answer: our side is closed, and what the client sent (its request) is read and
  // dropped until it closes, so that closing does not reset the connection and lose the 503.
  void linger(const std::shared_ptr<TlsRefusal>& self) {
    beast::get_lowest_layer(stream).async_read_some(net::buffer(scratch),
                                                    [self](beast::error_code ec, std::size_t) {
                                                      if (ec) return self->close();
                                                      self->linger(self);
                                                    });
  }
  void close() {
    beast::error_code ec;
    beast::get_lowest_layer(stream).socket().shutdown(tcp::socket::shutdown_both, ec);
    beast::get_lowest_layer(stream).close();
  }

  std::shared_ptr<SessionShared> shared;
  beast::ssl_stream<beast::tcp_stream> stream;
  char scratch[4096];
};

}  // namespace

void refuse_connection(const std::shared_ptr<SessionShared>& shared, tcp::socket socket,
                       net::ssl::context* tls) {
  if (tls) {
    if (shared->tls_refusals.fetch_add(1) >= kMaxTlsRefusals) {
      shared->tls_refusals.fetch_sub(1);
      beast::error_code ec;
      socket.close(ec);
      return;
    }
    auto refusal = std::make_shared<TlsRefusal>(shared, std::move(socket), *tls);
    // One deadline for all of it: tcp_stream's expiry holds until it is set again.
    beast::get_lowest_layer(refusal->stream)
        .expires_after(std::min<std::chrono::milliseconds>(shared->options.limits.header_timeout,
                                                           kTlsRefusalTimeout));
    refusal->stream.async_handshake(net::ssl::stream_base::server, [refusal](beast::error_code ec) {
      if (ec) return refusal->close();
      net::async_write(refusal->stream, net::buffer(busy_answer()),
                       [refusal](beast::error_code write_ec, std::size_t) {
                         if (write_ec) return refusal->close();
                         beast::error_code shut;
                         beast::get_lowest_layer(refusal->stream)
                             .socket()
                             .shutdown(tcp::socket::shutdown_send, shut);
                         refusal->linger(refusal);
                       });
    });
    return;
  }
  auto held = std::make_shared<tcp::socket>(std::move(socket));
  net::async_write(*held, net::buffer(busy_answer()), [held](beast::error_code, std::size_t) {
    beast::error_code ec;
    held->shutdown(tcp::socket::shutdown_both, ec);
    held->close(ec);
  });
}

}  // namespace mocarc::server
