// What the server's test files share: a server on its own thread over an archive, and a raw
// socket for clients that misbehave on purpose.
#pragma once

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "app.h"
#include "server/server.h"
#include "support/http_client.h"

namespace mocarc::servertest {

using server::Server;
using server::ServerOptions;

struct CliRun {
  int status;
  std::string out, err;
};

inline CliRun mocarc(std::vector<std::string> args) {
  args.insert(args.begin(), "mocarc");
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  std::ostringstream out, err;
  const int status = cli::run(static_cast<int>(argv.size()), argv.data(), out, err);
  return {status, out.str(), err.str()};
}

// A server on its own thread, stopped (drained) and joined by the destructor.
class RunningServer {
 public:
  explicit RunningServer(const ServerOptions& options) {
    auto bound = Server::bind(options);
    if (!bound) {
      ADD_FAILURE() << bound.error().message;
      return;
    }
    server_ = std::move(*bound);
    thread_ = std::thread([this] { server_->run(); });
  }
  ~RunningServer() {
    if (!server_) return;
    server_->stop();
    thread_.join();
  }
  explicit operator bool() const { return server_ != nullptr; }
  Server& operator*() { return *server_; }
  Server* operator->() { return server_.get(); }
  test::HttpClient client(test::HttpClientOptions options = {}) const {
    return test::HttpClient("127.0.0.1", server_->port(), std::move(options));
  }

 private:
  std::unique_ptr<Server> server_;
  std::thread thread_;
};

// A client socket that sends exactly what it is told, when it is told.
class RawSocket {
 public:
  explicit RawSocket(int port) {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<std::uint16_t>(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = connect(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0;
    const int yes = 1;
    setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof yes);
  }
  ~RawSocket() {
    if (fd_ >= 0) close(fd_);
  }
  RawSocket(const RawSocket&) = delete;
  RawSocket& operator=(const RawSocket&) = delete;

  bool connected() const { return connected_; }
  bool send_text(const std::string& text) {
    return ::send(fd_, text.data(), text.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(text.size());
  }
  // What arrives until the server closes the connection or `timeout` passes.
  std::string receive(std::chrono::milliseconds timeout, bool* closed = nullptr) {
    std::string out;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    if (closed) *closed = false;
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return out;
      pollfd p{fd_, POLLIN, 0};
      if (poll(&p, 1, static_cast<int>(left.count())) <= 0) return out;
      char buffer[65536];
      const ssize_t n = recv(fd_, buffer, sizeof buffer, 0);
      if (n <= 0) {
        if (closed) *closed = true;
        return out;
      }
      out.append(buffer, static_cast<std::size_t>(n));
    }
  }
  // Until `text` has arrived (or the connection closes, or the time is up).
  std::string receive_until(const std::string& text, std::chrono::milliseconds timeout) {
    std::string out;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (out.find(text) == std::string::npos && std::chrono::steady_clock::now() < deadline) {
      bool closed = false;
      out += receive(std::chrono::milliseconds(20), &closed);
      if (closed) break;
    }
    return out;
  }
  void close_now() {
    if (fd_ >= 0) close(fd_);
    fd_ = -1;
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
};

// The status of the first answer in `text` ("HTTP/1.1 404 ..."), 0 when there is none.
inline int status_of(const std::string& text) {
  if (text.rfind("HTTP/1.", 0) != 0 || text.size() < 12) return 0;
  return std::atoi(text.c_str() + 9);
}

}  // namespace mocarc::servertest
