// A Cyclone wait-set with a guard condition to wake it, every return code checked: the ingest thread
// and the camera source block on one instead of polling, and stop promptly when told to.
#pragma once

#include <dds/dds.h>

#include <cstdint>

#include "pointact/core/status.h"
#include "pointact/dds/endpoint.h"

namespace pointact::dds {

class WaitSet {
 public:
  WaitSet() = default;
  ~WaitSet();
  WaitSet(const WaitSet&) = delete;
  WaitSet& operator=(const WaitSet&) = delete;

  Status create(dds_entity_t participant);
  /// Wakes wait() when `reader` has a sample take() would take (kTakeMask).
  template <class T>
  Status attach(const Reader<T>& reader) {
    return attach_reader(reader.handle());
  }
  enum class Woke { kData, kTimeoutOrWake, kError };
  /// Blocks up to timeout_ns: kData when a reader has data; kTimeoutOrWake on a timeout or after wake()
  /// (which it then clears); kError when Cyclone fails (the caller stops waiting).
  Woke wait(std::int64_t timeout_ns);
  /// Wakes the current or next wait() (e.g. to stop its thread).
  void wake();
  /// A wake() that no wait() has consumed yet.
  bool woken() const;

 private:
  Status attach_reader(dds_entity_t reader);
  void destroy();
  dds_entity_t waitset_ = 0, guard_ = 0;
  static constexpr int kMaxConditions = 8;
  dds_entity_t conditions_[kMaxConditions] = {};
  int num_conditions_ = 0;
};

}  // namespace pointact::dds
