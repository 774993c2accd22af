// A progress bar on stderr for Monte Carlo loops (a periodic status line when stderr is not a terminal).
#pragma once

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>

namespace coopnav::cli {

class Progress {
  using Clock = std::chrono::steady_clock;

public:
  explicit Progress(std::size_t total) : total_(total), tty_(isatty(STDERR_FILENO) == 1), start_(Clock::now()) {}
  void tick() {
    std::lock_guard<std::mutex> lock(mutex_);
    ++done_;
    const auto now = Clock::now();
    const double since = std::chrono::duration<double>(now - last_).count();
    if (done_ == total_ || (tty_ && since > 0.1) || (!tty_ && since > 10.0)) {
      last_ = now;
      draw();
    }
  }
  void finish() {
    if (tty_) std::fputc('\n', stderr);
  }

private:
  void draw() {
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    const double eta = done_ ? elapsed / static_cast<double>(done_) * static_cast<double>(total_ - done_) : 0.0;
    const int pct = static_cast<int>(100.0 * static_cast<double>(done_) / static_cast<double>(total_));
    if (tty_) {
      constexpr int width = 30;
      const int fill = static_cast<int>(width * static_cast<double>(done_) / static_cast<double>(total_));
      std::fprintf(stderr, "\r[%s%s] %3d%%  %zu/%zu runs  %.1f s  ETA %.0f s   ", std::string(fill, '#').c_str(),
                   std::string(width - fill, '.').c_str(), pct, done_, total_, elapsed, eta);
    } else {
      std::fprintf(stderr, "mc: %zu/%zu runs (%d %%), %.1f s elapsed, ETA %.0f s\n", done_, total_, pct, elapsed, eta);
    }
    std::fflush(stderr);
  }
  std::mutex mutex_;
  std::size_t total_, done_ = 0;
  bool tty_;
  Clock::time_point start_, last_ = Clock::now();
};

}  // namespace coopnav::cli
