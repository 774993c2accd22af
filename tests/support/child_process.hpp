// A helper process that a test owns (coopnav-rogue, coopnav-dds-probe, ...): started with posix_spawn, output to
// a log file, always reaped.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace coopnav::test {

/// A helper process (e.g. coopnav-rogue) that the test owns: started with posix_spawn, stdout and stderr to
/// `log`, and always reaped: wait() waits for its exit, the destructor kills it if the test ended early. So no
/// process of one test lives on to talk into the next test's DDS domain.
class ChildProcess {
public:
  ChildProcess(std::vector<std::string> args, const std::filesystem::path& log) {
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    const int rc = posix_spawn(&pid_, argv[0], &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) pid_ = -1;
  }
  ~ChildProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  bool started() const { return pid_ > 0; }
  /// Sends `signal` and reaps the process (SIGKILL in a test of what survivors do when a peer dies).
  bool kill(int signal) {
    if (pid_ <= 0 || ::kill(pid_, signal) != 0) return false;
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
    return true;
  }
  /// Waits up to `timeout` for the exit; returns the exit code, or -1 if it had to be killed (or died of a signal).
  int wait(std::chrono::seconds timeout) {
    if (pid_ <= 0) return -1;
    const auto end = std::chrono::steady_clock::now() + timeout;
    int status = 0;
    while (std::chrono::steady_clock::now() < end) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
    return -1;
  }

private:
  pid_t pid_ = -1;
};

}  // namespace coopnav::test
