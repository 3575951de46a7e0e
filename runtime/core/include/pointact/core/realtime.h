// Optional real-time settings for the control thread (DESIGN.md §3): SCHED_FIFO priority, CPU affinity,
// locked memory. Each degrades to a warning (returned, for the caller to print) when not permitted.
#pragma once

#include <string>
#include <vector>

namespace pointact::core {

struct RealtimeSettings {
  int sched_fifo_priority = 0;  ///< 0 = leave the scheduler alone; 1..99 = SCHED_FIFO at that priority
  std::vector<int> cpus;        ///< empty = any CPU
  bool lock_memory = false;     ///< mlockall(MCL_CURRENT | MCL_FUTURE)
};

/// Applies `settings` to the calling thread (and the process, for mlockall). Returns one warning line
/// per setting that could not be applied (empty when all held).
std::vector<std::string> apply_realtime(const RealtimeSettings& settings);

}  // namespace pointact::core
