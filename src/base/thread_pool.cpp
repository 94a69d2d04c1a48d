#include "base/thread_pool.h"

namespace sarad {
namespace {
constexpr int kSpins = 20000;
}

ThreadPool::ThreadPool(int threads) {
  for (int slot = 1; slot < threads; ++slot) workers_.emplace_back([this, slot] { worker_loop(slot); });
}

ThreadPool::~ThreadPool() {
  stop_.store(true);
  generation_.fetch_add(1);
  generation_.notify_all();
  for (auto& t : workers_) t.join();
}

// Slot s takes items s, s + T, s + 2T, ...: a static split keeps each env on
// one thread, so results do not depend on scheduling.
void ThreadPool::work_on(int slot) {
  for (int i = slot; i < task_size_; i += threads()) (*task_)(i);
}

void ThreadPool::run(int n, const std::function<void(int)>& fn) {
  if (workers_.empty()) {
    for (int i = 0; i < n; ++i) fn(i);
    return;
  }
  task_ = &fn;
  task_size_ = n;
  pending_.store(static_cast<int>(workers_.size()));
  generation_.fetch_add(1, std::memory_order_release);
  generation_.notify_all();
  work_on(0);
  for (int spin = 0; pending_.load(std::memory_order_acquire) != 0; ++spin) {
    if (spin > kSpins) std::this_thread::yield();
  }
  task_ = nullptr;
}

void ThreadPool::worker_loop(int slot) {
  uint64_t seen = 0;
  while (true) {
    uint64_t now = generation_.load(std::memory_order_acquire);
    for (int spin = 0; now == seen && spin < kSpins; ++spin) now = generation_.load(std::memory_order_acquire);
    if (now == seen) {
      generation_.wait(seen, std::memory_order_acquire);
      continue;
    }
    seen = now;
    if (stop_.load()) return;
    work_on(slot);
    pending_.fetch_sub(1, std::memory_order_acq_rel);
  }
}

}  // namespace sarad
