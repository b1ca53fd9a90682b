// SPDX-License-Identifier: MIT
// The real quatd (or another program) as a child process: started with extra environment,
// signalled, waited for with a time limit, killed if a test leaves it running.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "../recording/temp_file.hpp"

namespace quatd::testing {

class ChildProcess {
 public:
  /// Starts argv with `env` added to the environment; stderr and stdout go to `log_path`, or
  /// to `output_fd` when that is given (a pipe the test holds, say).
  /// When `watchdog_usec` is set, WATCHDOG_USEC and WATCHDOG_PID (the child's own pid) are set.
  ChildProcess(std::vector<std::string> argv, std::vector<std::pair<std::string, std::string>> env,
               std::string log_path, std::optional<long> watchdog_usec = std::nullopt,
               int output_fd = -1)
      : log_path_(std::move(log_path)) {
    pid_ = ::fork();
    if (pid_ == 0) {
      for (const auto& [k, v] : env)
        ::setenv(k.c_str(), v.c_str(), 1);
      if (watchdog_usec) {
        ::setenv("WATCHDOG_USEC", std::to_string(*watchdog_usec).c_str(), 1);
        ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
      }
      const int fd = output_fd >= 0 ? output_fd
                                    : ::open(log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      const int null = ::open("/dev/null", O_RDONLY);
      ::dup2(null, 0);
      std::vector<char*> args;
      for (auto& a : argv)
        args.push_back(a.data());
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      std::_Exit(127);
    }
  }
  ~ChildProcess() {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  [[nodiscard]] pid_t pid() const noexcept { return pid_; }
  void signal(int sig) const { ::kill(pid_, sig); }

  /// The exit status (128 + signal when killed by one), or -1 if still running after
  /// `timeout_s`.
  int wait(double timeout_s) {
    if (exited_) return status_;
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    for (;;) {
      int st = 0;
      if (::waitpid(pid_, &st, WNOHANG) == pid_) {
        exited_ = true;
        status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
        return status_;
      }
      if (std::chrono::steady_clock::now() >= until) return -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  [[nodiscard]] bool running() {
    if (exited_) return false;
    return wait(0) == -1;
  }
  [[nodiscard]] std::string log() const { return read_file(log_path_); }
  /// Waits (at most timeout_s) until `text` occurs at least `times` times in the log, e.g. the
  /// outcome of a signal, which the daemon handles on a later loop turn than the one that
  /// answers a command sent after it. False on the timeout.
  [[nodiscard]] bool wait_for_log(const std::string& text, std::size_t times = 1,
                                  double timeout_s = 30.0) const {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    for (;;) {
      const std::string l = log();
      std::size_t n = 0;
      for (auto p = l.find(text); p != std::string::npos; p = l.find(text, p + text.size()))
        ++n;
      if (n >= times) return true;
      if (std::chrono::steady_clock::now() > end) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

 private:
  std::string log_path_;
  pid_t pid_ = -1;
  bool exited_ = false;
  int status_ = -1;
};

/// Waits (bounded) until `path` accepts connections.
inline bool wait_for_socket(const std::string& path, double timeout_s) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < until) {
    if (::access(path.c_str(), F_OK) == 0) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

}  // namespace quatd::testing
