// process::bound_teardown: a process that has written everything and then hangs in its teardown (as Fast DDS
// 2.9.1 once did for 90 s) ends within the limit with the exit code it was given; one that exits in time keeps
// its own code. Each case runs in a forked child.
// process::StateLines: the launcher's view of how far each agent is, read incrementally.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <thread>

#include "coopnav/process/launcher.hpp"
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

namespace {

/// Data lines of a state.csv counted independently: complete lines ('\n'-terminated) of the whole file, minus the
/// header; -1 if absent.
long reference_lines(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  if (!f) return -1;
  const std::string all((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  return static_cast<long>(std::count(all.begin(), all.end(), '\n')) - 1;
}

std::filesystem::path fresh_dir(const char* name) {
  const auto d = std::filesystem::temp_directory_path() /
                 (std::string("coopnav_") + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace

// As an agent writes it: a header, then lines in pieces (a line is complete only with its newline), the file
// appended to by a restarted incarnation, truncated, and replaced by another file. After every change the count
// equals a count of the whole file.
TEST(StateLines, CountsWhatAGrowingFileHoldsAfterEveryChange) {
  const auto dir = fresh_dir("state_lines");
  const auto path = dir / "state.csv";
  process::StateLines lines;
  EXPECT_EQ(lines(path), -1) << "absent";
  std::mt19937 rng(13);
  std::ofstream out(path, std::ios::binary);
  out << "t,step,x" << std::flush;
  EXPECT_EQ(lines(path), reference_lines(path)) << "the header without its newline";
  out << "\n" << std::flush;
  EXPECT_EQ(lines(path), 0);
  for (int step = 1; step <= 3000; ++step) {
    const std::string line = "0.02," + std::to_string(step) + ",1.5\n";
    const std::size_t cut = rng() % line.size();  // written in two pieces, looked at in between
    out << line.substr(0, cut) << std::flush;
    ASSERT_EQ(lines(path), reference_lines(path)) << "step " << step << ", a partial line";
    out << line.substr(cut) << std::flush;
    if (rng() % 3 == 0) {
      ASSERT_EQ(lines(path), reference_lines(path)) << "step " << step;
    }
  }
  EXPECT_EQ(lines(path), 3000);
  out.close();
  std::ofstream(path, std::ios::binary | std::ios::app) << "0.02,3001,1.5\n";  // a restarted incarnation appends
  EXPECT_EQ(lines(path), 3001);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << "t,step,x\n0,1,2\n";  // truncated
  EXPECT_EQ(lines(path), 1);
  const auto other = dir / "other.csv";
  std::ofstream(other, std::ios::binary) << "t,step,x\n0,1,2\n0,2,2\n0,3,2\n0,4,2\n0,5,2\n";
  std::filesystem::rename(other, path);  // replaced by a longer file
  EXPECT_EQ(lines(path), reference_lines(path));
  std::filesystem::remove(path);
  EXPECT_EQ(lines(path), -1) << "removed";
  std::filesystem::remove_all(dir);
}

// Watching a growing file costs what was appended, not the file: a 5 MB state.csv looked at 1000 times while
// 1000 lines are appended is read about once (reading it whole each time, as the launcher did, is 5 GB).
TEST(StateLines, ReadsOnlyWhatWasAppended) {
  const auto dir = fresh_dir("state_lines_cost");
  const auto path = dir / "state.csv";
  {
    std::ofstream out(path, std::ios::binary);
    out << "t,step,x\n";
    for (int step = 1; step <= 100000; ++step) out << "0.02," << step << ",1.234567890123,4.567890123456,0.1\n";
  }
  const auto size = std::filesystem::file_size(path);
  ASSERT_GT(size, 4'000'000u);
  process::StateLines lines;
  std::ofstream out(path, std::ios::binary | std::ios::app);
  for (int i = 1; i <= 1000; ++i) {
    out << "0.02," << 100000 + i << ",1.234567890123,4.567890123456,0.1\n" << std::flush;
    ASSERT_EQ(lines(path), 100000 + i);
  }
  EXPECT_LT(lines.bytes_read(), size + 100'000u) << "read more than the file and what was appended";
  std::filesystem::remove_all(dir);
}
