#include "support/http_client.h"

#include <brotli/decode.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <zlib.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <cctype>
#include <limits>
#include <stdexcept>
#include <type_traits>

namespace mocarc::test {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = net::ip::tcp;

namespace {

bool same_name(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}

}  // namespace

std::string HttpResponse::header(const std::string& name) const {
  for (const auto& [key, value] : headers) {
    if (same_name(key, name)) return value;
  }
  return "";
}

bool HttpResponse::has_header(const std::string& name) const {
  for (const auto& [key, value] : headers) {
    if (same_name(key, name)) return true;
  }
  return false;
}

std::string gunzip(const std::string& coded) {
  z_stream z{};
  if (inflateInit2(&z, 15 + 16) != Z_OK) throw std::runtime_error("inflateInit2");
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(coded.data()));
  z.avail_in = static_cast<uInt>(coded.size());
  std::string out;
  char buffer[65536];
  int rc = Z_OK;
  while (rc == Z_OK) {
    z.next_out = reinterpret_cast<Bytef*>(buffer);
    z.avail_out = sizeof buffer;
    rc = inflate(&z, Z_NO_FLUSH);
    out.append(buffer, sizeof buffer - z.avail_out);
    if (rc == Z_BUF_ERROR && z.avail_in == 0) break;
  }
  inflateEnd(&z);
  if (rc != Z_STREAM_END) throw std::runtime_error("gzip body is not whole");
  return out;
}

std::string unbrotli(const std::string& coded) {
  BrotliDecoderState* state = BrotliDecoderCreateInstance(nullptr, nullptr, nullptr);
  std::size_t available_in = coded.size();
  const auto* next_in = reinterpret_cast<const std::uint8_t*>(coded.data());
  std::string out;
  BrotliDecoderResult rc = BROTLI_DECODER_RESULT_NEEDS_MORE_OUTPUT;
  while (rc == BROTLI_DECODER_RESULT_NEEDS_MORE_OUTPUT) {
    std::size_t available_out = 0;
    rc = BrotliDecoderDecompressStream(state, &available_in, &next_in, &available_out, nullptr,
                                       nullptr);
    std::size_t size = 0;
    const std::uint8_t* produced = BrotliDecoderTakeOutput(state, &size);
    out.append(reinterpret_cast<const char*>(produced), size);
    if (rc == BROTLI_DECODER_RESULT_NEEDS_MORE_OUTPUT) continue;
  }
  BrotliDecoderDestroyInstance(state);
  if (rc != BROTLI_DECODER_RESULT_SUCCESS) throw std::runtime_error("br body is not whole");
  return out;
}

void write_self_signed_certificate(const std::string& cert_path, const std::string& key_path) {
  EVP_PKEY* key = EVP_EC_gen("P-256");
  X509* cert = X509_new();
  if (!key || !cert) throw std::runtime_error("OpenSSL: cannot make a key");
  X509_set_version(cert, 2);
  ASN1_INTEGER_set(X509_get_serialNumber(cert), 1);
  X509_gmtime_adj(X509_getm_notBefore(cert), -60);
  X509_gmtime_adj(X509_getm_notAfter(cert), 24 * 3600);
  X509_set_pubkey(cert, key);
  X509_NAME* name = X509_get_subject_name(cert);
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_ASC,
                             reinterpret_cast<const unsigned char*>("localhost"), -1, -1, 0);
  X509_set_issuer_name(cert, name);
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, cert, cert, nullptr, nullptr, 0);
  for (const auto& [nid, value] : {std::pair{NID_subject_alt_name, "DNS:localhost,IP:127.0.0.1"},
                                   std::pair{NID_basic_constraints, "critical,CA:TRUE"}}) {
    X509_EXTENSION* ext = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value);
    X509_add_ext(cert, ext, -1);
    X509_EXTENSION_free(ext);
  }
  if (X509_sign(cert, key, EVP_sha256()) == 0) throw std::runtime_error("OpenSSL: cannot sign");
  FILE* cert_file = std::fopen(cert_path.c_str(), "w");
  FILE* key_file = std::fopen(key_path.c_str(), "w");
  if (!cert_file || !key_file) throw std::runtime_error("cannot write the certificate");
  PEM_write_X509(cert_file, cert);
  PEM_write_PrivateKey(key_file, key, nullptr, nullptr, 0, nullptr, nullptr);
  std::fclose(cert_file);
  std::fclose(key_file);
  X509_free(cert);
  EVP_PKEY_free(key);
}

struct HttpClient::Impl {
  Impl(std::string host_in, int port_in, HttpClientOptions options_in)
      : host(std::move(host_in)),
        port(port_in),
        options(std::move(options_in)),
        tls_context(net::ssl::context::tls_client) {
    if (options.tls) {
      if (options.ca_file.empty()) {
        tls_context.set_verify_mode(net::ssl::verify_none);
      } else {
        tls_context.load_verify_file(options.ca_file);
        tls_context.set_verify_mode(net::ssl::verify_peer);
      }
    }
  }

  bool connected() const { return plain || secure; }

  void disconnect() {
    plain.reset();
    secure.reset();
    buffer.clear();
  }

  // Runs the context until `done` or the timeout; false (and the connection closed) on timeout.
  bool run_until(const bool& done) {
    io.restart();
    io.run_for(options.timeout);
    if (done) return true;
    disconnect();
    io.restart();
    io.poll();
    error = "timed out";
    return false;
  }

  bool connect() {
    disconnect();
    beast::error_code ec;
    tcp::resolver resolver(io);
    const auto found = resolver.resolve(host, std::to_string(port), ec);
    if (ec) {
      error = "resolve: " + ec.message();
      return false;
    }
    bool done = false;
    if (options.tls) {
      secure.emplace(io, tls_context);
      beast::get_lowest_layer(*secure).async_connect(
          found, [&](beast::error_code e, const tcp::endpoint&) {
            if (e) {
              ec = e;
              done = true;
              return;
            }
            SSL_set_tlsext_host_name(secure->native_handle(), host.c_str());
            secure->async_handshake(net::ssl::stream_base::client, [&](beast::error_code h) {
              ec = h;
              done = true;
            });
          });
    } else {
      plain.emplace(io);
      plain->async_connect(found, [&](beast::error_code e, const tcp::endpoint&) {
        ec = e;
        done = true;
      });
    }
    if (!run_until(done)) return false;
    if (ec) {
      error = "connect: " + ec.message();
      disconnect();
      return false;
    }
    return true;
  }

  template <class Stream>
  bool exchange(Stream& stream, http::request<http::string_body>& req, HttpResponse& out,
                bool head) {
    beast::error_code ec;
    bool done = false;
    http::response_parser<http::string_body> parser;
    parser.body_limit(std::numeric_limits<std::uint64_t>::max());
    parser.skip(head);
    http::async_write(stream, req, [&](beast::error_code e, std::size_t) {
      if (e) {
        ec = e;
        done = true;
        return;
      }
      http::async_read(stream, buffer, parser, [&](beast::error_code r, std::size_t) {
        ec = r;
        done = true;
      });
    });
    if (!run_until(done)) return false;
    if (ec) {
      error = ec.message();
      disconnect();
      return false;
    }
    auto& res = parser.get();
    out.status = static_cast<int>(res.result_int());
    for (const auto& field : res) {
      out.headers.emplace_back(std::string(field.name_string()), std::string(field.value()));
    }
    out.body = std::move(res.body());
    out.wire_body_bytes = out.body.size();
    // A HEAD answer names the coding of a body it does not carry.
    const std::string coding = head ? "" : out.header("Content-Encoding");
    if (coding == "gzip") out.body = gunzip(out.body);
    if (coding == "br") out.body = unbrotli(out.body);
    if (!res.keep_alive()) {
      if constexpr (!std::is_same_v<Stream, beast::tcp_stream>) {
        out.tls_close_notify = read_to_close_notify(stream);
      }
      disconnect();
    }
    return true;
  }

  // Reads what follows an answer on a connection the server closes: true when it is the TLS
  // close_notify (asio reports it as eof; a cut connection is stream_truncated).
  template <class Stream>
  bool read_to_close_notify(Stream& stream) {
    beast::error_code ec;
    bool done = false;
    char scratch[256];
    stream.async_read_some(net::buffer(scratch), [&](beast::error_code r, std::size_t) {
      ec = r;
      done = true;
    });
    if (!run_until(done)) return false;
    return ec == net::error::eof;
  }

  std::string host;
  int port;
  HttpClientOptions options;
  net::io_context io;
  net::ssl::context tls_context;
  std::optional<beast::tcp_stream> plain;
  std::optional<beast::ssl_stream<beast::tcp_stream>> secure;
  beast::flat_buffer buffer;
  std::string error;
};

HttpClient::HttpClient(std::string host, int port, HttpClientOptions options)
    : impl_(std::make_unique<Impl>(std::move(host), port, std::move(options))) {}
HttpClient::~HttpClient() = default;
HttpClient::HttpClient(HttpClient&&) noexcept = default;
HttpClient& HttpClient::operator=(HttpClient&&) noexcept = default;

const std::string& HttpClient::error() const { return impl_->error; }

std::optional<HttpResponse> HttpClient::request(const std::string& method,
                                                const std::string& target,
                                                const HttpHeaders& headers,
                                                const std::string& body) {
  Impl& s = *impl_;
  http::request<http::string_body> req;
  req.method_string(method);
  req.target(target);
  req.version(11);
  req.set(http::field::host, s.host);
  for (const auto& [name, value] : headers) req.set(name, value);
  if (!body.empty() || method == "PUT" || method == "POST") {
    req.body() = body;
    req.prepare_payload();
  }
  // Kept alive unless the caller says otherwise (`Connection: close`).
  if (req[http::field::connection].empty()) req.keep_alive(true);
  const bool head = method == "HEAD";
  // A kept connection the server has closed fails at once: then one fresh try.
  for (int attempt = 0; attempt < 2; ++attempt) {
    const bool reused = s.connected();
    if (!reused && !s.connect()) return std::nullopt;
    HttpResponse out;
    const bool ok =
        s.plain ? s.exchange(*s.plain, req, out, head) : s.exchange(*s.secure, req, out, head);
    if (ok) return out;
    if (!reused) return std::nullopt;
  }
  return std::nullopt;
}

}  // namespace mocarc::test
