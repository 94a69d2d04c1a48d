// A fixed pool of worker threads for fork-join loops.
//
// run(n, fn) calls fn(i) for i in [0, n), spread over the calling thread and
// the workers, and returns when all calls are done. The calls must be
// independent of each other: an idle thread may take over another's. Built for short, frequent
// batches (one VecEnv step): workers spin briefly before sleeping.
// run() must not be called concurrently from two threads.
#pragma once

#include <atomic>
#include <functional>
#include <thread>
#include <vector>

namespace sarad {

class ThreadPool {
 public:
  // `threads` counts the caller: 1 means no worker threads.
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }
  void run(int n, const std::function<void(int)>& fn);

 private:
  void worker_loop(int slot);
  void work_on(int slot);

  std::vector<std::thread> workers_;
  const std::function<void(int)>* task_ = nullptr;
  int task_size_ = 0;
  std::atomic<uint64_t> generation_{0};
  struct alignas(64) Cursor {
    std::atomic<int> value{0};  // next position to claim in a slot's share
  };
  std::vector<Cursor> cursors_;  // [slot]
  std::atomic<int> pending_{0};  // workers still busy with this batch
  std::atomic<int> sleepers_{0};  // workers blocked in generation_.wait()
  std::atomic<bool> stop_{false};
};

}  // namespace sarad
