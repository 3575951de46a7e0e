#include "pointact/kernels/thread_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <vector>

namespace pointact::kernels {
namespace {

struct Counts {
  std::vector<std::atomic<int>> hits;
  std::atomic<int> bad_thread{0};
  int threads;
  explicit Counts(int n, int t) : hits(static_cast<std::size_t>(n)), threads(t) {}
};

void count_task(void* ctx, int task, int thread) {
  auto* c = static_cast<Counts*>(ctx);
  c->hits[static_cast<std::size_t>(task)].fetch_add(1);
  if (thread < 0 || thread >= c->threads) c->bad_thread.fetch_add(1);
}

TEST(ThreadPool, RunsEveryTaskExactlyOnceAcrossManyJobs) {
  for (int threads : {1, 2, 3}) {
    ThreadPool pool(threads);
    EXPECT_EQ(pool.size(), threads);
    for (int job = 0; job < 500; ++job) {
      const int n = 1 + job % 37;
      Counts c(n, threads);
      pool.run(n, count_task, &c);
      for (int i = 0; i < n; ++i) ASSERT_EQ(c.hits[static_cast<std::size_t>(i)].load(), 1) << threads << " " << job;
      ASSERT_EQ(c.bad_thread.load(), 0);
    }
  }
}

TEST(ThreadPool, RunOnEachRunsOncePerThreadWithMatchingIndex) {
  for (int threads : {1, 2, 3}) {
    ThreadPool pool(threads);
    for (int job = 0; job < 300; ++job) {
      Counts c(threads, threads);
      pool.run_on_each(
          [](void* ctx, int task, int thread) {
            auto* cc = static_cast<Counts*>(ctx);
            if (task != thread) cc->bad_thread.fetch_add(1);
            count_task(ctx, task, thread);
          },
          &c);
      for (int i = 0; i < threads; ++i) ASSERT_EQ(c.hits[static_cast<std::size_t>(i)].load(), 1);
      ASSERT_EQ(c.bad_thread.load(), 0);
      pool.run(threads, count_task, &c);  // interleaving both kinds of job must work
      for (int i = 0; i < threads; ++i) ASSERT_EQ(c.hits[static_cast<std::size_t>(i)].load(), 2);
    }
  }
}

TEST(ThreadPool, NullPoolRunsInline) {
  Counts c(5, 1);
  parallel_run(nullptr, 5, count_task, &c);
  for (auto& h : c.hits) EXPECT_EQ(h.load(), 1);
}

}  // namespace
}  // namespace pointact::kernels
