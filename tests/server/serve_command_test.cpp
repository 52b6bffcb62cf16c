// `mocarc serve` as a child process: it prints where it listens once bound (an ephemeral port
// with --port 0), answers, and exits 0 on SIGTERM and SIGINT; it refuses a missing archive.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <regex>
#include <sstream>

#include "app.h"
#include "support/http_client.h"
#include "support/test_support.h"

namespace mocarc::server {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct Child {
  pid_t pid = -1;
  int out_fd = -1;  // the child's standard output
};

Child spawn(const std::vector<std::string>& args) {
  int pipe_fds[2];
  if (pipe(pipe_fds) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(pipe_fds[1], 1);
    const int null_fd = open("/dev/null", O_WRONLY);
    dup2(null_fd, 2);
    close(pipe_fds[0]);
    std::vector<const char*> argv = {"mocarc"};
    for (const auto& a : args) argv.push_back(a.c_str());
    argv.push_back(nullptr);
    execv(test::mocarc_binary().c_str(), const_cast<char* const*>(argv.data()));
    _exit(127);
  }
  close(pipe_fds[1]);
  return {pid, pipe_fds[0]};
}

// The first line the child writes, waiting at most `timeout`.
std::string first_line(int fd, std::chrono::milliseconds timeout) {
  std::string line;
  const auto deadline = Clock::now() + timeout;
  while (line.find('\n') == std::string::npos && Clock::now() < deadline) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, 100) <= 0) continue;
    char buffer[256];
    const ssize_t n = read(fd, buffer, sizeof buffer);
    if (n <= 0) break;
    line.append(buffer, static_cast<std::size_t>(n));
  }
  return line.substr(0, line.find('\n'));
}

// The exit status, or -1 if the child has not exited within `timeout`.
int wait_exit(pid_t pid, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    usleep(10 * 1000);
  }
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  return -1;
}

int run_cli(std::vector<std::string> args) {
  args.insert(args.begin(), "mocarc");
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  std::ostringstream out, err;
  return cli::run(static_cast<int>(argv.size()), argv.data(), out, err);
}

TEST(ServeCommand, PrintsItsAddressServesAndStopsOnSignals) {
  test::TempDir dir;
  const std::string db = (dir / "a.db").string();
  ASSERT_EQ(run_cli({"ingest", "--db", db, test::data_file("02_01.bvh").string()}), 0);
  for (int signal : {SIGTERM, SIGINT}) {
    Child child = spawn({"serve", "--db", db, "--port", "0", "--threads", "2"});
    ASSERT_GT(child.pid, 0);
    const std::string line = first_line(child.out_fd, std::chrono::seconds(10));
    std::smatch match;
    ASSERT_TRUE(std::regex_search(line, match, std::regex("http://127\\.0\\.0\\.1:([0-9]+)")))
        << "first line: '" << line << "'";
    const int port = std::stoi(match[1]);
    EXPECT_GT(port, 0);
    EXPECT_NE(line.find(db), std::string::npos) << line;

    test::HttpClient client("127.0.0.1", port);
    auto health = client.get("/health");
    ASSERT_TRUE(health);
    EXPECT_EQ(health->status, 200);
    auto frames = client.get("/clips/02_01/frames?from=0&to=10&format=csv");
    ASSERT_TRUE(frames);
    EXPECT_EQ(frames->status, 200);

    kill(child.pid, signal);
    EXPECT_EQ(wait_exit(child.pid, std::chrono::seconds(10)), 0) << "signal " << signal;
    close(child.out_fd);
    EXPECT_FALSE(test::HttpClient("127.0.0.1", port).get("/health")) << "still listening";
  }
}

TEST(ServeCommand, RefusesMissingArchiveAndBadOptions) {
  test::TempDir dir;
  const std::string missing = (dir / "missing.db").string();
  EXPECT_EQ(run_cli({"serve", "--db", missing, "--port", "0"}), 3);
  EXPECT_FALSE(fs::exists(missing));
  const std::string db = (dir / "a.db").string();
  ASSERT_EQ(run_cli({"ingest", "--db", db, test::data_file("02_01.bvh").string()}), 0);
  EXPECT_EQ(run_cli({"serve", "--db", db, "--port", "70000"}), 2);
  EXPECT_EQ(run_cli({"serve", "--db", db, "--threads", "-1"}), 2);
  EXPECT_EQ(run_cli({"serve", "--db", db, "--port", "x"}), 2);
}

}  // namespace
}  // namespace mocarc::server
