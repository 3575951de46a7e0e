#include "pointact/core/realtime.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

namespace pointact::core {

std::vector<std::string> apply_realtime(const RealtimeSettings& settings) {
  std::vector<std::string> warnings;
  if (settings.lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    warnings.push_back(std::string("mlockall failed (") + std::strerror(errno) +
                       "): memory stays pageable; grant CAP_IPC_LOCK or raise RLIMIT_MEMLOCK");
  }
  if (!settings.cpus.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    for (int c : settings.cpus) CPU_SET(c, &set);
    const int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
    if (rc != 0) warnings.push_back(std::string("CPU affinity not set (") + std::strerror(rc) + ")");
  }
  if (settings.sched_fifo_priority > 0) {
    sched_param sp{};
    sp.sched_priority = settings.sched_fifo_priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    if (rc != 0) {
      warnings.push_back(std::string("SCHED_FIFO priority ") + std::to_string(settings.sched_fifo_priority) +
                         " not set (" + std::strerror(rc) +
                         "): running at normal priority; grant CAP_SYS_NICE or set rtprio in limits.conf");
    }
  }
  return warnings;
}

}  // namespace pointact::core
