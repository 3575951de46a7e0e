#include "pointact/kernels/thread_pool.h"

#include "ukernels.h"

namespace pointact::kernels {
using internal::cpu_relax;

ThreadPool::ThreadPool(int num_threads) : num_threads_(num_threads < 1 ? 1 : num_threads) {
  if (num_threads_ > 1) {
    workers_ = new std::thread[num_threads_ - 1];
    for (int t = 1; t < num_threads_; ++t) workers_[t - 1] = std::thread([this, t] { worker_main(t); });
  }
}

ThreadPool::~ThreadPool() {
  stop_.store(true, std::memory_order_release);
  epoch_.fetch_add(1, std::memory_order_acq_rel);
  epoch_.notify_all();
  for (int t = 1; t < num_threads_; ++t) workers_[t - 1].join();
  delete[] workers_;
}

void ThreadPool::drain(int thread) {
  for (;;) {
    const int task = next_task_.fetch_add(1, std::memory_order_relaxed);
    if (task >= num_tasks_) break;
    fn_(ctx_, task, thread);
  }
}

void ThreadPool::worker_main(int thread) {
  std::uint32_t seen = 0;
  for (;;) {
    // Spin briefly (the head issues thousands of short jobs per chunk), then sleep on the futex.
    std::uint32_t now = epoch_.load(std::memory_order_acquire);
    for (int spin = 0; now == seen && spin < 20000; ++spin) {
      cpu_relax();
      now = epoch_.load(std::memory_order_acquire);
    }
    if (now == seen) {
      epoch_.wait(seen, std::memory_order_acquire);
      continue;
    }
    seen = now;
    if (stop_.load(std::memory_order_acquire)) return;
    if (per_thread_) {
      fn_(ctx_, thread, thread);
    } else {
      drain(thread);
    }
    // The caller waits for every worker, so no worker can still be inside a job when the next is set up.
    finished_.fetch_add(1, std::memory_order_acq_rel);
  }
}

void ThreadPool::publish(TaskFn fn, void* ctx, int num_tasks, bool per_thread) {
  fn_ = fn;
  ctx_ = ctx;
  num_tasks_ = num_tasks;
  per_thread_ = per_thread;
  next_task_.store(0, std::memory_order_relaxed);
  finished_.store(0, std::memory_order_relaxed);
  epoch_.fetch_add(1, std::memory_order_acq_rel);  // release: the fields above are visible to the workers
  epoch_.notify_all();
}

void ThreadPool::wait_for_workers() {
  while (finished_.load(std::memory_order_acquire) != num_threads_ - 1) cpu_relax();
}

void ThreadPool::run(int num_tasks, TaskFn fn, void* ctx) {
  if (num_tasks <= 0) return;
  if (num_threads_ == 1 || num_tasks == 1) {
    for (int t = 0; t < num_tasks; ++t) fn(ctx, t, 0);
    return;
  }
  publish(fn, ctx, num_tasks, false);
  drain(0);
  wait_for_workers();
}

void ThreadPool::run_on_each(TaskFn fn, void* ctx) {
  if (num_threads_ == 1) {
    fn(ctx, 0, 0);
    return;
  }
  publish(fn, ctx, num_threads_, true);
  fn(ctx, 0, 0);
  wait_for_workers();
}

void parallel_run_on_each(ThreadPool* pool, TaskFn fn, void* ctx) {
  if (pool != nullptr) {
    pool->run_on_each(fn, ctx);
  } else {
    fn(ctx, 0, 0);
  }
}

void parallel_run(ThreadPool* pool, int num_tasks, TaskFn fn, void* ctx) {
  if (pool != nullptr) {
    pool->run(num_tasks, fn, ctx);
  } else {
    for (int t = 0; t < num_tasks; ++t) fn(ctx, t, 0);
  }
}

}  // namespace pointact::kernels
