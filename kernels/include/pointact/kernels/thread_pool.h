// A fixed pool of kernel workers created once by the caller. run() hands out task indices through an
// atomic counter, the calling thread works too, and nothing is allocated per call.
#pragma once

#include <atomic>
#include <cstdint>
#include <thread>

namespace pointact::kernels {

using TaskFn = void (*)(void* ctx, int task, int thread);

class ThreadPool {
 public:
  /// `num_threads` counts the caller: 1 = no workers, everything runs inline.
  explicit ThreadPool(int num_threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return num_threads_; }

  /// Runs fn(ctx, task, thread) for every task in [0, num_tasks) and returns when all are done.
  /// `thread` is in [0, size()) and unique among concurrently running tasks (for per-thread scratch).
  void run(int num_tasks, TaskFn fn, void* ctx);

  /// Runs fn(ctx, t, t) exactly once on each thread t in [0, size()): a static partition, so a thread
  /// touches the same slice of weights on every call and finds it in its own cache.
  void run_on_each(TaskFn fn, void* ctx);

 private:
  void worker_main(int thread);
  void publish(TaskFn fn, void* ctx, int num_tasks, bool per_thread);
  void wait_for_workers();
  void drain(int thread);

  int num_threads_;
  std::thread* workers_ = nullptr;
  // One job at a time: the caller publishes fn/ctx/num_tasks, then bumps epoch_.
  std::atomic<std::uint32_t> epoch_{0};
  std::atomic<int> next_task_{0};
  std::atomic<int> finished_{0};
  std::atomic<bool> stop_{false};
  TaskFn fn_ = nullptr;
  void* ctx_ = nullptr;
  int num_tasks_ = 0;
  bool per_thread_ = false;
};

/// pool->run_on_each() if non-null, else fn(ctx, 0, 0).
void parallel_run_on_each(ThreadPool* pool, TaskFn fn, void* ctx);

/// Runs on `pool` if non-null, else inline on the calling thread.
void parallel_run(ThreadPool* pool, int num_tasks, TaskFn fn, void* ctx);

}  // namespace pointact::kernels
