// The batch runners' one thread pool: n independent jobs pulled by index, and how a batch stops early.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace devcomp {

// Asked, while a batch runs, whether to stop it: true stops it between jobs. The Python binding
// installs one on its calling thread (Python's signal handlers, so SIGINT and SIGTERM end a native
// batch within one simulation); C++ callers install none.
using StopCheck = bool (*)();
inline thread_local StopCheck batch_stop_check = nullptr;

// What parallel_for throws when its stop check said stop: the batch's results are incomplete.
struct BatchStopped : std::exception {
  const char* what() const noexcept override { return "the batch was stopped"; }
};

// On a stoppable batch's worker threads, the batch's stop flag; elsewhere null.
inline thread_local const std::atomic<bool>* batch_stopping = nullptr;

// Every this many steps an episode asks whether its batch was stopped, so that a stop need not
// wait for a long episode to end (a relaxed load: free beside a physics step).
constexpr int kStopEverySteps = 64;

// Throws BatchStopped, inside a job of a stopped batch, at step t of an episode: its result would
// be dropped anyway. Outside a stoppable batch (a single evaluation, C++ callers) it never throws.
inline void stop_if_batch_stopped(int t) {
  if (t % kStopEverySteps == kStopEverySteps - 1 && batch_stopping != nullptr &&
      batch_stopping->load(std::memory_order_relaxed))
    throw BatchStopped();
}

// Installs `check` as this thread's stop check for the scope's lifetime.
class StopCheckScope {
 public:
  explicit StopCheckScope(StopCheck check) : previous_(batch_stop_check) { batch_stop_check = check; }
  ~StopCheckScope() { batch_stop_check = previous_; }
  StopCheckScope(const StopCheckScope&) = delete;
  StopCheckScope& operator=(const StopCheckScope&) = delete;

 private:
  StopCheck previous_;
};

// How often the calling thread asks its stop check while the workers run.
constexpr std::chrono::milliseconds kStopPoll{20};

// Calls job(k, worker) for every k in 0..n-1 on min(workers, n) threads. Workers pull the next
// index, and each job writes only its own result slot, so which worker ran a job cannot change any
// result. The first exception stops the pulling and is rethrown here once every worker has
// finished. With no stop check the calling thread is worker 0; with one, it asks the check every
// kStopPoll while the workers run, and a true ends every worker's current job at its next stop point
// (stop_if_batch_stopped), then throws BatchStopped. workers >= 1.
template <typename Job>
void parallel_for(std::size_t n, std::size_t workers, Job&& job) {
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stopped{false};
  std::exception_ptr failure;
  std::mutex failure_lock;
  auto work = [&](std::size_t worker) {
    try {
      for (std::size_t k = next++; k < n && !stopped; k = next++) job(k, worker);
    } catch (const BatchStopped&) {
      // the batch was stopped mid-job: nothing to report, parallel_for throws BatchStopped itself
    } catch (...) {
      std::lock_guard<std::mutex> hold(failure_lock);
      if (!failure) failure = std::current_exception();
      next = n;
    }
  };
  workers = std::min(workers, std::max<std::size_t>(n, 1));
  const StopCheck check = batch_stop_check;
  std::vector<std::thread> pool;
  pool.reserve(workers);
  if (check == nullptr) {
    for (std::size_t w = 1; w < workers; ++w) pool.emplace_back(work, w);
    work(0);
    for (std::thread& thread : pool) thread.join();
  } else {
    std::mutex running_lock;
    std::condition_variable finished;
    std::size_t running = workers;
    for (std::size_t w = 0; w < workers; ++w)
      pool.emplace_back([&, w] {
        batch_stopping = &stopped;
        work(w);
        std::lock_guard<std::mutex> hold(running_lock);
        if (--running == 0) finished.notify_one();
      });
    std::unique_lock<std::mutex> wait(running_lock);
    while (!finished.wait_for(wait, kStopPoll, [&] { return running == 0; })) {
      if (stopped) continue;
      wait.unlock();
      if (check()) stopped = true;
      wait.lock();
    }
    wait.unlock();
    for (std::thread& thread : pool) thread.join();
    if (stopped) throw BatchStopped();
  }
  if (failure) std::rethrow_exception(failure);
}

}  // namespace devcomp
