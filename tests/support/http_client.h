// A small HTTP/1.1 client for the server's tests, on Boost.Beast: one keep-alive connection,
// plain or TLS, reopened when the server has closed it; gzip and br bodies are decoded, as a
// browser would (the Content-Encoding header stays visible).
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace mocarc::test {

using HttpHeaders = std::vector<std::pair<std::string, std::string>>;

struct HttpResponse {
  int status = 0;
  HttpHeaders headers;
  std::string body;  // decoded when the server coded it
  std::size_t wire_body_bytes = 0;
  // TLS, an answer after which the server closed: whether it ended the TLS session with
  // close_notify (a client can then tell the end from a cut connection).
  bool tls_close_notify = false;

  // The first header of that name (case-insensitive), "" when absent.
  std::string header(const std::string& name) const;
  bool has_header(const std::string& name) const;
};

struct HttpClientOptions {
  bool tls = false;
  std::string ca_file;  // trusted for TLS; empty: any certificate is accepted
  std::chrono::milliseconds timeout{30'000};
};

class HttpClient {
 public:
  HttpClient(std::string host, int port, HttpClientOptions options = {});
  ~HttpClient();
  HttpClient(HttpClient&&) noexcept;
  HttpClient& operator=(HttpClient&&) noexcept;

  // Nothing when no whole answer came (refused, closed, timed out); `error()` says why.
  std::optional<HttpResponse> request(const std::string& method, const std::string& target,
                                      const HttpHeaders& headers = {},
                                      const std::string& body = "");
  std::optional<HttpResponse> get(const std::string& target, const HttpHeaders& headers = {}) {
    return request("GET", target, headers);
  }
  const std::string& error() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A self-signed certificate for CN=localhost and IP 127.0.0.1, and its key, as PEM files (an EC
// P-256 key, valid for a day), made with OpenSSL's API so the tests need no openssl command.
void write_self_signed_certificate(const std::string& cert_path, const std::string& key_path);

// Decoded content codings, for tests that read a coded body themselves.
std::string gunzip(const std::string& coded);
std::string unbrotli(const std::string& coded);

}  // namespace mocarc::test
