// Monte Carlo tasks on `jobs` threads, reduced in task order: the results do not depend on the thread count.
#pragma once

#include <atomic>
#include <cstddef>
#include <exception>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace coopnav::cli {

/// Runs task(i) for i = 0..total-1 on `jobs` threads; reduce(i, outcome) is called under a lock in ascending i,
/// after_each() after every task. The first task to throw stops the rest; its error is rethrown as
/// std::runtime_error("mc: " + describe(i) + ": " + what) once every thread has ended.
template <class Task, class Reduce, class Describe, class AfterEach>
void ordered_parallel(std::size_t total, int jobs, Task task, Reduce reduce, Describe describe, AfterEach after_each) {
  using Outcome = decltype(task(std::size_t{0}));
  std::map<std::size_t, Outcome> pending;
  std::size_t next_reduce = 0;
  std::mutex mutex;
  std::atomic<std::size_t> next_task{0};
  std::atomic<bool> failed{false};
  std::string failure;
  auto worker = [&] {
    for (;;) {
      const std::size_t i = next_task.fetch_add(1);
      if (i >= total || failed) return;
      Outcome r;
      try {
        r = task(i);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!failed) failure = describe(i) + ": " + e.what();
        failed = true;
        return;
      }
      {
        std::lock_guard<std::mutex> lock(mutex);
        pending.emplace(i, std::move(r));
        for (auto it = pending.find(next_reduce); it != pending.end(); it = pending.find(next_reduce)) {
          reduce(next_reduce, it->second);
          pending.erase(it);
          ++next_reduce;
        }
      }
      after_each();
    }
  };
  std::vector<std::thread> threads;
  for (int j = 0; j < jobs; ++j) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  if (failed) throw std::runtime_error("mc: " + failure);
}

}  // namespace coopnav::cli
