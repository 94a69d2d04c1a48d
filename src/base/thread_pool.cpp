#include "base/thread_pool.h"

#include <algorithm>
#include <chrono>

namespace sarad {
namespace {
constexpr int kSpins = 20000;  // busy polls before yielding
// An idle worker keeps polling (yielding the core) this long before it
// sleeps, so batches that come every millisecond or two find it awake.
constexpr auto kAwake = std::chrono::milliseconds(3);
}

ThreadPool::ThreadPool(int threads) : cursors_(std::max(threads, 1)) {
  for (int slot = 1; slot < threads; ++slot) workers_.emplace_back([this, slot] { worker_loop(slot); });
}

ThreadPool::~ThreadPool() {
  stop_.store(true);
  generation_.fetch_add(1);
  generation_.notify_all();  // unconditionally: a worker may be about to sleep
  for (auto& t : workers_) t.join();
}

// Slot s owns the contiguous block [s n / T, (s + 1) n / T) and claims its
// items in order; when its own are done it steals the others' unclaimed ones.
// Items thus stay on one thread (warm caches, no false sharing between
// neighbouring items) unless the threads run unevenly.
void ThreadPool::work_on(int slot) {
  const int t = threads();
  for (int k = 0; k < t; ++k) {
    const int owner = (slot + k) % t;
    const int begin = owner * task_size_ / t, end = (owner + 1) * task_size_ / t;
    for (int i = begin + cursors_[owner].value.fetch_add(1); i < end; i = begin + cursors_[owner].value.fetch_add(1)) {
      (*task_)(i);
    }
  }
}

void ThreadPool::run(int n, const std::function<void(int)>& fn) {
  if (workers_.empty()) {
    for (int i = 0; i < n; ++i) fn(i);
    return;
  }
  task_ = &fn;
  task_size_ = n;
  for (auto& c : cursors_) c.value.store(0, std::memory_order_relaxed);
  pending_.store(static_cast<int>(workers_.size()));
  generation_.fetch_add(1, std::memory_order_seq_cst);
  if (sleepers_.load(std::memory_order_seq_cst) > 0) generation_.notify_all();  // a syscall: only when needed
  work_on(0);
  for (int spin = 0; pending_.load(std::memory_order_acquire) != 0; ++spin) {
    if (spin > kSpins) {
      std::this_thread::yield();
    } else {
      __builtin_ia32_pause();
    }
  }
  task_ = nullptr;
}

void ThreadPool::worker_loop(int slot) {
  uint64_t seen = 0;
  while (true) {
    uint64_t now = generation_.load(std::memory_order_acquire);
    for (int spin = 0; now == seen && spin < kSpins; ++spin) {
      __builtin_ia32_pause();
      now = generation_.load(std::memory_order_acquire);
    }
    for (const auto until = std::chrono::steady_clock::now() + kAwake;
         now == seen && std::chrono::steady_clock::now() < until;) {
      std::this_thread::yield();
      now = generation_.load(std::memory_order_acquire);
    }
    if (now == seen) {
      sleepers_.fetch_add(1, std::memory_order_seq_cst);
      if (generation_.load(std::memory_order_seq_cst) == seen) generation_.wait(seen, std::memory_order_seq_cst);
      sleepers_.fetch_sub(1, std::memory_order_seq_cst);
      continue;
    }
    seen = now;
    if (stop_.load()) return;
    work_on(slot);
    pending_.fetch_sub(1, std::memory_order_acq_rel);
  }
}

}  // namespace sarad
