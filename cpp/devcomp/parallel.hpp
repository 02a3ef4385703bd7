// The batch runners' one thread pool: n independent jobs pulled by index.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace devcomp {

// Calls job(k, worker) for every k in 0..n-1 on min(workers, n) threads, the calling thread being
// worker 0. Workers pull the next index, and each job writes only its own result slot, so which
// worker ran a job cannot change any result. The first exception stops the pulling and is rethrown
// here once every worker has finished. workers >= 1.
template <typename Job>
void parallel_for(std::size_t n, std::size_t workers, Job&& job) {
  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;
  std::mutex failure_lock;
  auto work = [&](std::size_t worker) {
    try {
      for (std::size_t k = next++; k < n; k = next++) job(k, worker);
    } catch (...) {
      std::lock_guard<std::mutex> hold(failure_lock);
      if (!failure) failure = std::current_exception();
      next = n;
    }
  };
  workers = std::min(workers, std::max<std::size_t>(n, 1));
  std::vector<std::thread> pool;
  pool.reserve(workers - 1);
  for (std::size_t w = 1; w < workers; ++w) pool.emplace_back(work, w);
  work(0);
  for (std::thread& thread : pool) thread.join();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace devcomp
