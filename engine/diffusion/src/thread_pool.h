// A fixed set of worker threads for the CPU diffusion kernels: fork-join over a small number of
// tasks (one per slab of planes), the calling thread taking part. Internal to coab_diffusion.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace coab::diffusion::detail {

class ThreadPool {
 public:
  // `threads` >= 1 participants: threads - 1 workers plus the caller of run(). Creating a worker
  // can fail (std::system_error); the constructor then keeps the ones it got, so size() may be
  // smaller than asked: never less than 1.
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }

  // Runs fn(task) for every task in [0, tasks), each exactly once, spread over the participants;
  // returns when all have finished. fn must not throw. Not reentrant.
  void run(int tasks, const std::function<void(int)>& fn);

 private:
  void workerLoop();
  void drain();

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  std::uint64_t generation_ = 0;  // guarded by mutex_
  bool stop_ = false;             // guarded by mutex_
  const std::function<void(int)>* fn_ = nullptr;
  int tasks_ = 0;
  std::atomic<int> next_{0};
  std::atomic<int> busy_{0};  // workers still inside the current generation
};

}  // namespace coab::diffusion::detail
