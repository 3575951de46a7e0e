#include "transition_log.h"

#include "log_line.h"

namespace pointact::node {

void TransitionLog::observe(const pipeline::TickReport& r) {
  if (r.grounding_accepted) {
    const double* a = r.target_point_m;
    const double* b = r.placement_point_m;
    log_line(
        "pointactd: grounding accepted (episode %llu): target (%.3f, %.3f, %.3f) m, placement (%.3f, %.3f, %.3f) m",
        static_cast<unsigned long long>(r.episode_id), a[0], a[1], a[2], b[0], b[1], b[2]);
  }
  if (r.episode_id != last_episode_) {
    last_episode_ = r.episode_id;
    log_line("pointactd: episode %llu: sub-goal reach_target", static_cast<unsigned long long>(last_episode_));
  }
  if (r.subgoal_switched || r.subgoal != last_subgoal_) {
    log_line("pointactd: episode %llu: sub-goal %s", static_cast<unsigned long long>(r.episode_id),
             pipeline::to_string(r.subgoal));
    last_subgoal_ = r.subgoal;
  }
  if (r.blocking != last_blocking_) {
    if (r.blocking != 0) {
      char text[pipeline::kDetailCapacity];
      pipeline::reasons_to_text(r.blocking, text, sizeof text);
      log_line("pointactd: no motion [%s]: %s", text, r.detail);
    } else {
      log_line("pointactd: moving (sub-goal %s)", pipeline::to_string(r.subgoal));
    }
    last_blocking_ = r.blocking;
  }
}

}  // namespace pointact::node
