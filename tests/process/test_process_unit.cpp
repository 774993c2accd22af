// process::bound_teardown: a process that has written everything and then hangs in its teardown (as Fast DDS
// 2.9.1 once did for 90 s) ends within the limit with the exit code it was given; one that exits in time keeps
// its own code. Each case runs in a forked child.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <thread>

#include "coopnav/process/process.hpp"

using namespace coopnav;
using Clock = std::chrono::steady_clock;

namespace {

/// Runs `child` in a forked process; returns its exit code (-1 if it died of a signal or outlived 20 s) and the
/// seconds it took.
template <class F>
std::pair<int, double> run_child(F child) {
  const auto start = Clock::now();
  const pid_t pid = ::fork();
  if (pid == 0) {
    child();
    std::_Exit(99);
  }
  int status = 0;
  while (::waitpid(pid, &status, WNOHANG) == 0) {
    if (Clock::now() - start > std::chrono::seconds(20)) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return {-1, 20.0};
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const double s = std::chrono::duration<double>(Clock::now() - start).count();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, s};
}

}  // namespace

TEST(BoundTeardown, EndsAHungTeardownWithTheGivenCode) {
  const auto [code, seconds] = run_child([] {
    process::bound_teardown(std::chrono::seconds(1), 7);
    std::this_thread::sleep_for(std::chrono::seconds(15));  // the hung teardown
  });
  EXPECT_EQ(code, 7);
  EXPECT_GE(seconds, 0.9);
  EXPECT_LT(seconds, 5.0);
}

TEST(BoundTeardown, AProcessThatExitsInTimeKeepsItsCode) {
  const auto [code, seconds] = run_child([] {
    process::bound_teardown(std::chrono::seconds(5), 7);
    std::exit(3);
  });
  EXPECT_EQ(code, 3);
  EXPECT_LT(seconds, 4.0);
}
