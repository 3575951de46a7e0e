#include "pointact/pipeline/subgoal.h"

namespace pointact::pipeline {

void SubgoalTracker::reset(std::uint64_t episode_id) {
  episode_id_ = episode_id;
  active_ = Subgoal::kReachTarget;
  closed_ = false;
  closed_at_z_m_ = 0;
}

SubgoalEvent SubgoalTracker::update(double width_m, double tcp_z_m) {
  SubgoalEvent ev;
  if (active_ == Subgoal::kTransportToPlacement) return ev;  // latched for the episode
  const bool holding = width_m < config_.closed_width_m && width_m > config_.empty_width_m;
  if (holding && !closed_) {
    closed_ = true;
    closed_at_z_m_ = tcp_z_m;
    ev.closed_now = true;
  } else if (!holding) {
    closed_ = false;  // opened again (or shut on nothing): the rise counts from the next closing
  }
  if (closed_ && tcp_z_m - closed_at_z_m_ > config_.rise_m) {
    active_ = Subgoal::kTransportToPlacement;
    ev.switched = true;
  }
  return ev;
}

const char* to_string(Subgoal s) { return s == Subgoal::kReachTarget ? "reach_target" : "transport_to_placement"; }

}  // namespace pointact::pipeline
