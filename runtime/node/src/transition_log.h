// What pointactd logs about the control loop: transitions only (a grounding accepted, a new episode, a
// sub-goal switch, motion blocked or resumed with its reasons), never a line per tick unless asked.
#pragma once

#include <cstdint>

#include "pointact/pipeline/pipeline.h"

namespace pointact::node {

class TransitionLog {
 public:
  /// Logs what changed since the previous report. Allocation-free.
  void observe(const pipeline::TickReport& r);

 private:
  std::uint32_t last_blocking_ = 0xFFFFFFFFu;  // nothing logged yet: the first report always logs
  pipeline::Subgoal last_subgoal_ = pipeline::Subgoal::kReachTarget;
  std::uint64_t last_episode_ = 0;
};

}  // namespace pointact::node
