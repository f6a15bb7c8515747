// Independent tasks on a few std::threads (outfits of make-garments, frames of
// make-capture): each thread takes the next index until all are taken, a task fails,
// or the job is cancelled.
#pragma once
#include <atomic>
#include <exception>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/util/error.h"
#include "core/util/job.h"

namespace pd {

// Runs task(i) for i in [0, count) on max(1, threads) threads and returns when all are
// done. After the first failure no new task starts; its message is rethrown as pd::Error
// once every thread has joined. With `ctx`, cancellation stops taking tasks and
// JobCancelled is thrown at the end.
inline void run_parallel_tasks(int count, int threads, const std::function<void(int)>& task, JobContext* ctx = nullptr) {
  std::atomic<int> next{0};
  std::mutex mu;
  std::string error;
  auto worker = [&] {
    while (true) {
      const int i = next++;
      if (i >= count) return;
      {
        std::lock_guard<std::mutex> lock(mu);
        if (!error.empty()) return;
      }
      try {
        if (ctx && ctx->cancelled()) return;
        task(i);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mu);
        if (error.empty()) error = e.what();
        return;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < std::max(1, threads); ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (!error.empty()) throw Error(error);
  if (ctx) ctx->check_cancelled();
}

}  // namespace pd
