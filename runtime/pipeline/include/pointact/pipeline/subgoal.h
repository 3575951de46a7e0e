// The sub-goal state machine of method.md §2: reach the target, then transport to the placement once
// the gripper has closed on something (width below a threshold but not fully shut) and the TCP has
// risen more than `rise_m` since it closed. Latched per episode; a new episode resets it.
#pragma once

#include <cstdint>

namespace pointact::pipeline {

enum class Subgoal : std::uint8_t { kReachTarget = 0, kTransportToPlacement = 1 };

struct SubgoalConfig {
  double closed_width_m = 0.04;  ///< sum of finger widths below this = gripper closed
  double empty_width_m = 0.002;  ///< at or below this = fully shut on nothing (no switch)
  double rise_m = 0.01;          ///< TCP rise after closing that switches to placement
};

struct SubgoalEvent {
  bool switched = false;    ///< this update switched to transport
  bool closed_now = false;  ///< this update saw the gripper close
};

class SubgoalTracker {
 public:
  explicit SubgoalTracker(const SubgoalConfig& config = {}) : config_(config) {}
  /// New episode: back to reaching the target.
  void reset(std::uint64_t episode_id);
  /// Feeds one robot state (finger widths summed, TCP z in the base frame, metres).
  SubgoalEvent update(double finger_width_sum_m, double tcp_z_m);
  Subgoal active() const { return active_; }
  std::uint64_t episode_id() const { return episode_id_; }
  double closed_at_z_m() const { return closed_at_z_m_; }

 private:
  SubgoalConfig config_;
  std::uint64_t episode_id_ = 0;
  Subgoal active_ = Subgoal::kReachTarget;
  bool closed_ = false;
  double closed_at_z_m_ = 0;
};

const char* to_string(Subgoal s);

}  // namespace pointact::pipeline
