// DESIGN.md §3: after start-up the control thread and the kernel workers allocate nothing. This binary
// interposes the C allocator (operator new goes through it too) and counts calls made on the threads
// the node reports as "control" and "kernel", over >= 1000 ticks of the full pipeline: DDS takes of
// state, instruction and grounding, VL features through the triple buffer, lifts of new groundings,
// the head, and the hand-off of every chunk and health sample to the publisher thread.
// Frees are counted and printed, not asserted (see below).
#include <execinfo.h>
#include <malloc.h>

#include <algorithm>

#include "node_test_env.h"
#include "pointact/core/latency_stats.h"

// glibc's own entry points, which the interposers forward to (their reserved names are glibc's).
// NOLINTBEGIN(bugprone-reserved-identifier)
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);
void* __libc_memalign(std::size_t, std::size_t);
}
// NOLINTEND(bugprone-reserved-identifier)

namespace {
thread_local bool t_tracked = false;
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocs{0}, g_frees{0};
// The first allocations' call stacks, printed on failure so a regression names its culprit.
void* g_stack[3][16];
int g_stack_depth[3];
thread_local bool t_in_backtrace = false;
inline void count(std::atomic<long>& c) {
  if (!t_tracked || !g_counting.load(std::memory_order_relaxed)) return;
  const long i = c.fetch_add(1, std::memory_order_relaxed);
  if (&c == &g_allocs && i < 3 && !t_in_backtrace) {
    t_in_backtrace = true;
    g_stack_depth[i] = backtrace(g_stack[i], 16);
    t_in_backtrace = false;
  }
}
}  // namespace

extern "C" {
void* malloc(std::size_t n) {
  count(g_allocs);
  return __libc_malloc(n);
}
void* calloc(std::size_t a, std::size_t b) {
  count(g_allocs);
  return __libc_calloc(a, b);
}
void* realloc(void* p, std::size_t n) {
  count(g_allocs);
  return __libc_realloc(p, n);
}
void free(void* p) {
  if (p != nullptr) count(g_frees);
  __libc_free(p);
}
void* memalign(std::size_t a, std::size_t n) {
  count(g_allocs);
  return __libc_memalign(a, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  count(g_allocs);
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, std::size_t a, std::size_t n) {
  count(g_allocs);
  *out = __libc_memalign(a, n);
  return *out != nullptr ? 0 : 12;
}
}

namespace pointact::testing {
namespace {

std::atomic<int> g_tracked_threads{0};
void track_thread(const char* role, void*) {
  if (std::strcmp(role, "control") == 0 || std::strcmp(role, "kernel") == 0) {
    t_tracked = true;
    g_tracked_threads.fetch_add(1);
  }
}

TEST(NodeZeroAlloc, InterposerSeesAllocationsOnTrackedThreads) {
  // The counter itself works: an allocation on a tracked thread is seen (so 0 below means something).
  t_tracked = true;
  g_counting = true;
  const long before = g_allocs.load();
  void* volatile p = std::malloc(64);
  std::free(p);
  auto* q = new std::vector<int>(100);
  delete q;
  g_counting = false;
  t_tracked = false;
  EXPECT_GE(g_allocs.load() - before, 2);
}

TEST(NodeZeroAlloc, ControlThreadAndKernelWorkersAllocateNothingOver1000Ticks) {
  if (model_path().empty()) GTEST_FAIL() << "POINTACT_SMALL_MODEL is not set";
  {
    void* warm[4];
    backtrace(warm, 4);  // loads the unwinder now, not inside the first counted allocation
  }
  const std::string dir = make_world("zero_alloc");
  node::NodeConfig cfg = make_config(dir, 76);
  cfg.control_mode = "back_to_back";
  cfg.threads = 2;
  // Freshness is not what this test is about: on a loaded machine the set-up below can take longer than
  // the default feature age limit, and a stale-features hold would stop the motion it counts.
  cfg.pipeline.features_max_age_ns = 60'000'000'000;
  std::unique_ptr<node::Node> n;
  const Status created = node::Node::create(cfg, &n, nullptr, track_thread, nullptr);
  ASSERT_TRUE(created.is_ok()) << created.message();
  Peer peer(76);
  peer.set_state(default_state);
  RunningNode running(std::move(n));
  peer.instruction(1, "put the red cube on the plate");
  peer.features(1);
  peer.grounding(1, peer.wait_image(), 600, 500, 800, 700);
  const auto& st = running.node->stats();
  ASSERT_TRUE(eventually([&] { return st.motion_chunks.load() >= 100; })) << "no motion";
  EXPECT_EQ(g_tracked_threads.load(), 2) << "control + 1 kernel worker expected";

  g_allocs = 0;
  g_frees = 0;
  g_counting = true;
  const std::uint64_t start = st.motion_chunks.load(), start_ticks = st.ticks.load();
  const std::uint64_t accepted0 = st.groundings_accepted.load(), features0 = st.features_received.load();
  // New groundings (lift), new VL features (K/V recompute) and a sub-goal switch inside the window.
  for (int i = 0; i < 5; ++i) {
    peer.grounding(1, peer.wait_image(), 500 + 20 * i, 500, 800, 700);
    peer.features(1, 0, 0.1f + 0.01f * i);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  peer.set_state([](msgs::RobotState* s) { s->finger_width_m[0] = s->finger_width_m[1] = 0.012; });
  // The closed gripper must be seen at the old height before the rise (ticks, not a sleep: a loaded
  // machine stretches a tick past any fixed wait).
  const std::uint64_t closed_at = st.ticks.load();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(eventually([&] { return st.ticks.load() >= closed_at + 5; }, 30));
  peer.set_state([](msgs::RobotState* s) { s->tcp_position_m[2] += 0.02; });
  ASSERT_TRUE(eventually([&] { return st.subgoal_switches.load() == 1; }, 30)) << "no sub-goal switch";
  ASSERT_TRUE(eventually([&] { return st.motion_chunks.load() >= start + 1000; }, 120));
  g_counting = false;
  const std::uint64_t ticks = st.ticks.load() - start_ticks;

  EXPECT_GE(st.groundings_accepted.load() - accepted0, 3u) << "the window must include lifts";
  EXPECT_GE(st.features_received.load() - features0, 3u);
  EXPECT_EQ(st.subgoal_switches.load(), 1u);
  EXPECT_EQ(g_allocs.load(), 0) << "allocations on the control thread / kernel workers over " << ticks << " ticks";
  for (long i = 0; i < std::min(3L, g_allocs.load()); ++i) {
    std::printf("allocation %ld:\n", i);
    std::fflush(stdout);
    backtrace_symbols_fd(g_stack[i], g_stack_depth[i], 1);
  }
  // Frees are not asserted: a take can drop Cyclone's last reference to a received sample's serialised
  // data, which its receive thread allocated; the take then frees it on our thread (libddsc, observed).
  std::printf("frees on the tracked threads: %ld (Cyclone releasing received serdata)\n", g_frees.load());
  running.shutdown();

  double p50 = 0, p50m = 0, p50h = 0, p50n = 0, p99 = 0, p99m = 0, p99h = 0, p99n = 0;
  running.node->latency_us(50, &p50, &p50m, &p50h, &p50n);
  running.node->latency_us(99, &p99, &p99m, &p99h, &p99n);
  std::printf(
      "%llu ticks counted. tick latency over the last %d ticks (us): p50 %.1f p99 %.1f with the head; "
      "head alone p50 %.1f p99 %.1f; tick without the head p50 %.1f p99 %.1f\n",
      static_cast<unsigned long long>(ticks), core::LatencyStats::kWindow, p50m, p99m, p50h, p99h, p50n, p99n);
}

}  // namespace
}  // namespace pointact::testing
