// `quadlab serve` as a child process, for the tests that need the real binary (SIGTERM, kill -9,
// exit codes): started with --port 0 and the test's own data folder, its port read from the
// start-up line, and killed and reaped if a failed ASSERT leaves it running.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace quadlab::testproc {

class ServeProcess {
 public:
  /// Starts `binary serve --port 0 --data data_dir [extra...]` with stdout and stderr in
  /// `log_path` (emptied first, before the fork: a restart must not read the previous server's
  /// port line before the child's O_TRUNC), and waits up to 10 s for the port line.
  static ServeProcess Start(const std::string& binary, const std::string& data_dir,
                            const std::string& log_path,
                            const std::vector<std::string>& extra = {}) {
    ::close(::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644));
    std::vector<std::string> args = {binary, "serve", "--port", "0", "--data", data_dir};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;  // built before the fork: the child only calls async-signal-safe
    for (auto& a : args) argv.push_back(a.data());  // functions until exec
    argv.push_back(nullptr);
    ServeProcess p;
    p.log_ = log_path;
    p.pid_ = ::fork();
    if (p.pid_ == 0) {
      const int o = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(o, 1);
      ::dup2(o, 2);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    for (int i = 0; i < 400 && p.port_ == 0 && p.pid_ > 0; ++i) {
      const std::string text = p.Log();
      const auto at = text.find("http://127.0.0.1:");
      if (at != std::string::npos) p.port_ = std::atoi(text.c_str() + at + 17);
      std::this_thread::sleep_for(std::chrono::milliseconds(25));
    }
    return p;
  }

  ServeProcess() = default;
  ServeProcess(const ServeProcess&) = delete;
  ServeProcess& operator=(const ServeProcess&) = delete;
  ServeProcess(ServeProcess&& o) noexcept
      : pid_(std::exchange(o.pid_, -1)), port_(o.port_), log_(std::move(o.log_)) {}
  ~ServeProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      Reap();
    }
  }

  pid_t pid() const { return pid_; }
  /// The port from the start-up line; 0 if none came within 10 s.
  int port() const { return port_; }
  /// What the server printed so far (for failure messages).
  std::string Log() const {
    std::ifstream f(log_);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  }
  bool Signal(int sig) const { return pid_ > 0 && ::kill(pid_, sig) == 0; }
  /// Waits for the exit; returns the wait status.
  int Reap() {
    int status = 0;
    if (pid_ > 0) ::waitpid(std::exchange(pid_, -1), &status, 0);
    return status;
  }
  /// Waits up to `seconds` for the exit: the wait status, or -1 if it is still running.
  int WaitExit(double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (pid_ > 0 && std::chrono::steady_clock::now() < end) {
      int st = 0;
      if (::waitpid(pid_, &st, WNOHANG) == pid_) {
        pid_ = -1;
        return st;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return -1;
  }

 private:
  pid_t pid_{-1};
  int port_{0};
  std::string log_;
};

}  // namespace quadlab::testproc
